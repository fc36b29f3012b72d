# parex-spy: the live view of a fleet.
add_executable(parex-spy parex_spy.cpp)
target_link_libraries(parex-spy PRIVATE parex_bus parex_cli CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json parex_warnings)
