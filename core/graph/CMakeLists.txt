# core/graph: the happening-level planning graph, its reduction and critical path.
add_library(parex_graph ${PAREX_LIBRARY_TYPE} src/build.cpp src/plan_graph.cpp src/export.cpp)
target_include_directories(parex_graph PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(parex_graph PUBLIC parex_pddl PRIVATE nlohmann_json::nlohmann_json parex_warnings)
parex_public_library(parex_graph graph)
