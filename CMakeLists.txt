# parex: executes PDDL temporal plans on robot fleets over DDS.
cmake_minimum_required(VERSION 3.20)
project(parex VERSION 0.3.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# The libraries a robot program links (core, bus, agents, client) are shared: an installed program
# and the robot programs built against the package then load one copy, and their vendor libraries
# stay private to them. Everything else is static and position independent (it links into those).
set(PAREX_LIBRARY_TYPE SHARED)
# A library of the package: parex::NAME, its file versioned by the release (0.x: major.minor).
function(parex_public_library target name)
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name} VERSION ${PROJECT_VERSION}
                        SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
endfunction()
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
include(GNUInstallDirs)
# Installed programs find the installed libraries next to them, under any prefix.
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

option(PAREX_BUILD_TESTS "Build the tests" ON)
option(PAREX_BUILD_FUZZERS "Build the libFuzzer targets (needs clang)" ON)
# AddressSanitizer and UndefinedBehaviorSanitizer on everything built here (scripts/test-sanitized):
# any undefined behaviour ends the process. The suppressions (tests/sanitizers/) name vendor frames.
option(PAREX_SANITIZE "Build with -fsanitize=address,undefined" OFF)
if(PAREX_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g -O1)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(CycloneDDS REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(tinyxml2 REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(Threads REQUIRED)

# Warnings as errors on our own code only: generated and third-party code is compiled
# without them (see parex_warnings below, applied per target).
add_library(parex_warnings INTERFACE)
target_compile_options(parex_warnings INTERFACE -Wall -Wextra -Werror)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 reports false positives on std::string concatenation at -O3 (GCC bug 105329).
  target_compile_options(parex_warnings INTERFACE -Wno-restrict)
endif()

add_subdirectory(idl)
add_subdirectory(core)
add_subdirectory(executor)
add_subdirectory(action_agents)
add_subdirectory(planner_bridge)
add_subdirectory(tools)
add_subdirectory(python)

add_library(parex_core INTERFACE)
target_link_libraries(parex_core INTERFACE parex_bt parex_graph parex_pddl)
set_target_properties(parex_core PROPERTIES EXPORT_NAME core)
include(cmake/install.cmake)
include(cmake/package.cmake)

if(PAREX_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
