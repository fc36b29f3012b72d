# core/bt: behaviour-tree builders (compact, paper) and exports; the runtime joins it.
add_library(parex_bt ${PAREX_LIBRARY_TYPE} src/builders.cpp src/export.cpp src/groot.cpp src/runtime.cpp src/trace.cpp)
target_include_directories(parex_bt PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(parex_bt PUBLIC parex_graph PRIVATE tinyxml2::tinyxml2 nlohmann_json::nlohmann_json parex_warnings)
parex_public_library(parex_bt bt)
