# The libFuzzer targets, built with clang as a project of their own (the main build may use
# another compiler). The main build runs this through ExternalProject; nothing is downloaded.
cmake_minimum_required(VERSION 3.20)
project(parex_fuzz LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT PAREX_ROOT)
  get_filename_component(PAREX_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
endif()

add_library(parex_warnings INTERFACE)
function(parex_public_library target name)  # static here: nothing to version
endfunction()
add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -g -O1)
add_link_options(-fsanitize=address,undefined)
add_subdirectory(${PAREX_ROOT}/core/pddl ${CMAKE_BINARY_DIR}/pddl)

foreach(target domain problem plan)
  string(TOUPPER ${target} upper)
  add_executable(fuzz_${target} fuzz_targets.cpp)
  target_compile_definitions(fuzz_${target} PRIVATE PAREX_FUZZ_${upper})
  target_link_libraries(fuzz_${target} PRIVATE parex_pddl)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
