# planner_bridge: planners for parex-plan solve (external ones today), on core only, no DDS.
add_library(parex_planner STATIC src/external.cpp)
target_include_directories(parex_planner PUBLIC include)
target_link_libraries(parex_planner PRIVATE parex_warnings)
