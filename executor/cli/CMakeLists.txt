# The executor's command-line programs, and the signal handling they share.
add_library(parex_cli INTERFACE)
target_include_directories(parex_cli INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(parex_cli INTERFACE Threads::Threads fmt::fmt)
set_target_properties(parex_cli PROPERTIES EXPORT_NAME cli)

add_executable(parex-executor parex_executor.cpp)
target_link_libraries(parex-executor PRIVATE parex_groot parex_daemon parex_dispatch parex_sim parex_pddl parex_planner parex_cli nlohmann_json::nlohmann_json CLI11::CLI11 fmt::fmt spdlog::spdlog parex_warnings)
