# executor/dispatch: the DDS dispatcher (bidding, assignment, status) behind the runtime.
add_library(parex_dispatch STATIC src/dds_dispatcher.cpp src/plan_run.cpp)
target_include_directories(parex_dispatch PUBLIC include)
target_link_libraries(parex_dispatch PUBLIC parex_bus parex_bt parex_pddl PRIVATE spdlog::spdlog parex_warnings)
