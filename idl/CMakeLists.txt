# Generates the wire types for both vendors at build time; generated code is never committed.
set(PAREX_IDL ${CMAKE_CURRENT_SOURCE_DIR}/parex.idl)

# Fast DDS: fastddsgen has no CMake helper, and its output is not deterministic.
set(fast_out ${CMAKE_CURRENT_BINARY_DIR}/fastdds)
file(MAKE_DIRECTORY ${fast_out})
set(fast_generated ${fast_out}/parex.cxx ${fast_out}/parex.h
                   ${fast_out}/parexPubSubTypes.cxx ${fast_out}/parexPubSubTypes.h)
find_program(FASTDDSGEN fastddsgen REQUIRED)
add_custom_command(
  OUTPUT ${fast_generated}
  COMMAND ${FASTDDSGEN} -replace -cs -d ${fast_out} ${PAREX_IDL}
  DEPENDS ${PAREX_IDL}
  COMMENT "fastddsgen parex.idl"
  VERBATIM)
add_library(parex_idl_fastdds STATIC ${fast_out}/parex.cxx ${fast_out}/parexPubSubTypes.cxx)
target_include_directories(parex_idl_fastdds PUBLIC ${fast_out})
target_link_libraries(parex_idl_fastdds PUBLIC fastrtps fastcdr)
set_target_properties(parex_idl_fastdds PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Cyclone DDS: the C API only (Debian ships no cyclonedds-cxx).
idlc_generate(TARGET parex_idl_cyclone_gen FILES ${PAREX_IDL} WARNINGS no-implicit-extensibility)
add_library(parex_idl_cyclonedds INTERFACE)
target_link_libraries(parex_idl_cyclonedds INTERFACE parex_idl_cyclone_gen CycloneDDS::ddsc)
