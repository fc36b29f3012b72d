# executor/groot: Groot2 live monitoring (BehaviorTree.CPP 4's ZeroMQ protocol).
find_package(cppzmq REQUIRED)
add_library(parex_groot STATIC src/groot_server.cpp)
target_include_directories(parex_groot PUBLIC include)
target_link_libraries(parex_groot PRIVATE cppzmq Threads::Threads parex_warnings)
