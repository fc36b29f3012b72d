# parex-plan: the offline tools (check, check-trace, graph, tree, report, solve), above core and
# the planners.
add_executable(parex-plan parex_plan.cpp)
target_link_libraries(parex-plan PRIVATE parex_report parex_planner parex_pddl parex_graph parex_bt CLI11::CLI11 fmt::fmt parex_warnings)
