# core/sim: execution in virtual time (simulated agents, duration models), generated plans.
add_library(parex_sim STATIC src/simulation.cpp src/lattice.cpp)
target_include_directories(parex_sim PUBLIC include)
target_link_libraries(parex_sim PUBLIC parex_bt PRIVATE parex_warnings)
