# core/report: a run's trace as one self-contained HTML page (parex-plan report).
add_library(parex_report STATIC src/report.cpp)
target_include_directories(parex_report PUBLIC include)
target_link_libraries(parex_report PUBLIC parex_bt PRIVATE parex_pddl parex_graph fmt::fmt parex_warnings)
