# parex-core-bench: Google Benchmark of the BT builders and the plan checker.
find_package(benchmark REQUIRED)
add_executable(parex-core-bench core_bench.cpp)
target_link_libraries(parex-core-bench PRIVATE parex_bt benchmark::benchmark parex_warnings)
target_compile_definitions(parex-core-bench PRIVATE PAREX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
