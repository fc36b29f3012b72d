# action_agents/: the agent library (one Performer per action) and the simulated robot agent.
add_library(parex_agents ${PAREX_LIBRARY_TYPE} src/agent.cpp src/fleet.cpp src/command.cpp)
target_include_directories(parex_agents PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(parex_agents PUBLIC parex_bus Eigen3::Eigen PRIVATE yaml-cpp parex_warnings)

add_executable(parex-agent cli/parex_agent.cpp)
target_link_libraries(parex-agent PRIVATE parex_agents parex_cli CLI11::CLI11 fmt::fmt parex_warnings)
parex_public_library(parex_agents agents)
