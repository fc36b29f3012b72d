# The bus: a vendor-neutral interface (include/) with one backend folder per DDS vendor.
add_library(parex_bus_fastdds OBJECT fastdds/fastdds_bus.cpp)
target_include_directories(parex_bus_fastdds PRIVATE include)
target_link_libraries(parex_bus_fastdds PRIVATE parex_idl_fastdds parex_warnings spdlog::spdlog)

add_library(parex_bus_cyclonedds OBJECT cyclonedds/cyclonedds_bus.cpp)
target_include_directories(parex_bus_cyclonedds PRIVATE include)
target_link_libraries(parex_bus_cyclonedds PRIVATE parex_idl_cyclonedds parex_warnings spdlog::spdlog)

add_library(parex_bus STATIC src/bus.cpp src/messages.cpp src/sender_check.cpp)
target_include_directories(parex_bus PUBLIC include)
target_link_libraries(parex_bus PRIVATE parex_bus_fastdds parex_bus_cyclonedds parex_warnings OpenSSL::Crypto spdlog::spdlog
                      PUBLIC Threads::Threads)
