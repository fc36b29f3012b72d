# executor/daemon: the serving executor (parex-executor --serve) and the request checks.
add_library(parex_daemon STATIC src/daemon.cpp src/request_check.cpp)
target_include_directories(parex_daemon PUBLIC include)
target_link_libraries(parex_daemon PUBLIC parex_dispatch PRIVATE parex_planner fmt::fmt parex_warnings)
