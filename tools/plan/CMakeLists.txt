# parex-plan: offline tools (check, graph, tree, solve as they land).
add_executable(parex-plan parex_plan.cpp)
target_link_libraries(parex-plan PRIVATE parex_report parex_planner parex_pddl parex_graph parex_bt CLI11::CLI11 fmt::fmt parex_warnings)
