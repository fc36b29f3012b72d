# core/graph: the happening-level planning graph, its reduction and critical path.
add_library(parex_graph STATIC src/build.cpp src/plan_graph.cpp src/export.cpp)
target_include_directories(parex_graph PUBLIC include)
target_link_libraries(parex_graph PUBLIC parex_pddl PRIVATE nlohmann_json::nlohmann_json parex_warnings)
