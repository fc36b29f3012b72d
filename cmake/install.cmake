# What `cmake --install` puts under the prefix: the programs, the shared libraries a robot program
# links with their public headers, the CMake package (find_package(parex)), the configs, the
# licence. Components: `runtime` (programs, libraries, configs; the package parex) and
# `development` (headers, the CMake package, the libraries' link names; parex-dev).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(PAREX_CONFIGS_INSTALL_DIR ${CMAKE_INSTALL_DATADIR}/parex/configs)
set(PAREX_CMAKE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/parex)

set(parex_programs parex-executor parex-agent parex-ctl parex-spy parex-plan parex-keys parex-bench parex-core-bench)
install(TARGETS ${parex_programs} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)

set(parex_libraries parex_pddl parex_graph parex_bt parex_core parex_bus parex_agents parex_client parex_cli)
install(TARGETS ${parex_libraries} EXPORT parexTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT runtime NAMELINK_COMPONENT development
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
foreach(dir core/pddl core/graph core/bt executor/bus action_agents executor/client executor/cli)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${dir}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT development)
endforeach()

install(FILES ${PROJECT_BINARY_DIR}/executor/bus/include/parex/bus/version.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/parex/bus
        COMPONENT development)

install(EXPORT parexTargets NAMESPACE parex:: DESTINATION ${PAREX_CMAKE_INSTALL_DIR} COMPONENT development)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/parexConfig.cmake.in ${PROJECT_BINARY_DIR}/parexConfig.cmake
                              INSTALL_DESTINATION ${PAREX_CMAKE_INSTALL_DIR} PATH_VARS PAREX_CONFIGS_INSTALL_DIR)
# 0.x: a minor version may change the interfaces, so only the same major.minor is compatible.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/parexConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/parexConfig.cmake ${PROJECT_BINARY_DIR}/parexConfigVersion.cmake
        DESTINATION ${PAREX_CMAKE_INSTALL_DIR} COMPONENT development)

install(DIRECTORY ${PROJECT_SOURCE_DIR}/configs/ DESTINATION ${PAREX_CONFIGS_INSTALL_DIR} COMPONENT runtime)
install(FILES ${PROJECT_SOURCE_DIR}/LICENSE DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/parex RENAME copyright COMPONENT runtime)
install(FILES ${PROJECT_SOURCE_DIR}/LICENSE DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/parex-dev RENAME copyright COMPONENT development)
