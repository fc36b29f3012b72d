# The executor's command-line programs.
add_executable(parex-executor parex_executor.cpp)
target_link_libraries(parex-executor PRIVATE parex_sim parex_pddl CLI11::CLI11 fmt::fmt parex_warnings)
