# core/: pure C++, no DDS. Each module has public headers under include/parex/<module>/.
add_subdirectory(pddl)
add_subdirectory(graph)
add_subdirectory(bt)
add_subdirectory(sim)
add_subdirectory(report)
add_subdirectory(bench)
