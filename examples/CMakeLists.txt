# Example command streams, generated at build time with cmdbuf's CommandWriter so they always
# match the command table. `cellframe disasm --raw build/examples/light_volume.rsx` lists one.
add_executable(cellframe_example_stream light_volume.cpp)
target_link_libraries(cellframe_example_stream PRIVATE cellframe::cmdbuf cellframe_warnings)

set(CELLFRAME_EXAMPLE_STREAM ${CMAKE_CURRENT_BINARY_DIR}/light_volume.rsx)
add_custom_command(OUTPUT ${CELLFRAME_EXAMPLE_STREAM}
                   COMMAND cellframe_example_stream ${CELLFRAME_EXAMPLE_STREAM}
                   DEPENDS cellframe_example_stream
                   COMMENT "Writing example RSX stream light_volume.rsx")
add_custom_target(example_streams ALL DEPENDS ${CELLFRAME_EXAMPLE_STREAM})
