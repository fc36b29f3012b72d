# tools/: command-line programs that sit above core/ and planner_bridge/ and need no DDS.
add_subdirectory(plan)
