# planner_bridge: planners for parex-plan solve (the embedded one and external ones), on core only, no DDS.
add_library(parex_planner STATIC src/external.cpp src/builtin.cpp src/replan.cpp
  src/embedded/grounding.cpp src/embedded/relaxation.cpp src/embedded/search.cpp src/embedded/temporal_relaxation.cpp
  src/embedded/improve.cpp src/embedded/schedule.cpp src/embedded/polish.cpp)
target_include_directories(parex_planner PUBLIC include)
target_link_libraries(parex_planner PUBLIC parex_pddl PRIVATE parex_graph fmt::fmt parex_warnings)
