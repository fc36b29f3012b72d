# python/: the `parex` Python module. The package's Python files and the native part
# (_parex, pybind11) are put together in ${CMAKE_BINARY_DIR}/python/parex, so that the build tree
# is importable (PYTHONPATH=build/python), and installed to lib/python3/dist-packages/parex.
# The system's Python (the one the Debian package is for), when no other is asked for.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "the Python the module parex is built for")
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG)
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(WARNING "python/: the parex Python module is not built (it needs python3-dev and pybind11-dev: scripts/setup)")
  set(PAREX_PYTHON OFF PARENT_SCOPE)
  return()
endif()
set(PAREX_PYTHON ON PARENT_SCOPE)

set(package_dir ${CMAKE_BINARY_DIR}/python/parex)
pybind11_add_module(parex_python MODULE NO_EXTRAS src/module.cpp)
set_target_properties(parex_python PROPERTIES OUTPUT_NAME _parex LIBRARY_OUTPUT_DIRECTORY ${package_dir}
                      # Installed in PREFIX/lib/python3/dist-packages/parex: the libraries are in PREFIX/LIBDIR.
                      INSTALL_RPATH "$ORIGIN/../../../../${CMAKE_INSTALL_LIBDIR}")
target_link_libraries(parex_python PRIVATE parex_agents parex_client parex_pddl parex_planner parex_warnings)
set(python_sources __init__.py __main__.py plan.py)
foreach(f ${python_sources})
  configure_file(parex/${f} ${package_dir}/${f} COPYONLY)
endforeach()

set(PAREX_PYTHON_INSTALL_DIR lib/python3/dist-packages/parex)
install(TARGETS parex_python LIBRARY DESTINATION ${PAREX_PYTHON_INSTALL_DIR} COMPONENT runtime)
list(TRANSFORM python_sources PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/parex/)
install(FILES ${python_sources} DESTINATION ${PAREX_PYTHON_INSTALL_DIR} COMPONENT runtime)
