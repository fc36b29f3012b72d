# The bus: a vendor-neutral interface (include/) with one backend folder per DDS vendor.
add_library(parex_bus_fastdds OBJECT fastdds/fastdds_bus.cpp)
target_include_directories(parex_bus_fastdds PRIVATE include ${CMAKE_CURRENT_BINARY_DIR}/include)
target_link_libraries(parex_bus_fastdds PRIVATE parex_idl_fastdds parex_warnings spdlog::spdlog)

add_library(parex_bus_cyclonedds OBJECT cyclonedds/cyclonedds_bus.cpp)
target_include_directories(parex_bus_cyclonedds PRIVATE include ${CMAKE_CURRENT_BINARY_DIR}/include)
target_link_libraries(parex_bus_cyclonedds PRIVATE parex_idl_cyclonedds parex_warnings spdlog::spdlog)

add_library(parex_bus ${PAREX_LIBRARY_TYPE} src/bus.cpp src/messages.cpp src/sender_check.cpp)
configure_file(version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/include/parex/bus/version.hpp @ONLY)
target_include_directories(parex_bus PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                           $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(parex_bus PRIVATE parex_bus_fastdds parex_bus_cyclonedds parex_warnings OpenSSL::Crypto spdlog::spdlog
                      PUBLIC Threads::Threads)
parex_public_library(parex_bus bus)
