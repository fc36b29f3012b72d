# core/sim: execution in virtual time (simulated agents, duration models).
add_library(parex_sim STATIC src/simulation.cpp)
target_include_directories(parex_sim PUBLIC include)
target_link_libraries(parex_sim PUBLIC parex_bt PRIVATE parex_warnings)
