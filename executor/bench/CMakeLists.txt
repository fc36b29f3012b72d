# parex-bench: scenario and transport benchmarks.
add_executable(parex-bench main.cpp dds_rtt.cpp)
target_link_libraries(parex-bench PRIVATE parex_bus CLI11::CLI11 fmt::fmt parex_warnings)
