# parex-keys: the credentials of a secure fleet (DDS Security), made with openssl.
add_executable(parex-keys parex_keys.cpp)
target_link_libraries(parex-keys PRIVATE CLI11::CLI11 fmt::fmt parex_warnings)
