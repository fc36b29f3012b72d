# core/bt: behaviour-tree builders (compact, paper) and exports; the runtime joins it.
add_library(parex_bt STATIC src/builders.cpp src/export.cpp)
target_include_directories(parex_bt PUBLIC include)
target_link_libraries(parex_bt PUBLIC parex_graph PRIVATE tinyxml2::tinyxml2 parex_warnings)
