# A robot program of its own, built against an installed parex: find_package(parex) and nothing
# of parex's source tree.
#   cmake -S . -B build [-DCMAKE_PREFIX_PATH=/where/parex/is/installed] && cmake --build build
cmake_minimum_required(VERSION 3.20)
project(sciroc_robot LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(parex 0.3 CONFIG REQUIRED)

add_executable(sciroc-robot robot.cpp)
target_link_libraries(sciroc-robot PRIVATE parex::agents parex::cli)
# The SciRoc map and fleet the package installs, as the default --fleet.
target_compile_definitions(sciroc-robot PRIVATE SCIROC_FLEET="${parex_CONFIGS_DIR}/sciroc/fleet.yaml")
