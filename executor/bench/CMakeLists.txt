# parex-bench: scenario and transport benchmarks.
add_executable(parex-bench main.cpp dds_rtt.cpp sciroc.cpp dispatch_latency.cpp daemon_latency.cpp fleet.cpp floor.cpp keymap.cpp solve.cpp soak.cpp award.cpp policy.cpp)
target_link_libraries(parex-bench PRIVATE parex_report parex_daemon parex_client parex_bus parex_dispatch parex_sim parex_pddl parex_planner CLI11::CLI11 fmt::fmt parex_warnings)
target_compile_definitions(parex-bench PRIVATE PAREX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# LEMON (liblemon-dev, header templates): the reference the award's solver is measured against.
find_package(LEMON REQUIRED CONFIG NAMES lemon)
target_include_directories(parex-bench SYSTEM PRIVATE ${LEMON_INCLUDE_DIRS})
