# executor/: the bus (DDS backends), and the executor, dispatcher and spy programs built on it.
add_subdirectory(bus)
add_subdirectory(dispatch)
add_subdirectory(daemon)
add_subdirectory(client)
add_subdirectory(groot)
add_subdirectory(bench)
add_subdirectory(cli)
add_subdirectory(spy)
