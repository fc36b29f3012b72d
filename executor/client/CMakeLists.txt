# executor/client: the C++ client library of a serving executor, and parex-ctl built on it.
add_library(parex_client ${PAREX_LIBRARY_TYPE} src/client.cpp)
target_include_directories(parex_client PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(parex_client PUBLIC parex_bus PRIVATE fmt::fmt parex_warnings)

add_executable(parex-ctl src/parex_ctl.cpp)
target_link_libraries(parex-ctl PRIVATE parex_client parex_pddl parex_cli CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json parex_warnings)
parex_public_library(parex_client client)
