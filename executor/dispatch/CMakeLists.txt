# executor/dispatch: the DDS dispatcher (bidding, assignment, status) behind the runtime.
add_library(parex_dispatch STATIC
  src/dds_dispatcher.cpp src/bidding.cpp src/award.cpp src/policy.cpp src/fleet_sim.cpp src/assignments.cpp src/channels.cpp src/deadlines.cpp
  src/plan_run.cpp src/replanning.cpp src/assignment.cpp)
target_include_directories(parex_dispatch PUBLIC include)
target_link_libraries(parex_dispatch PUBLIC parex_bus parex_bt parex_pddl parex_planner Eigen3::Eigen PRIVATE nlohmann_json::nlohmann_json fmt::fmt spdlog::spdlog parex_warnings)
