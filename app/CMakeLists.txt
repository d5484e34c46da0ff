# app: the `cellframe` command line. The logic of each subcommand lives in cellframe_app (a
# library the tests link); main.cpp only parses arguments and maps results to exit codes.
cellframe_module(app
  SOURCES src/disasm_command.cpp src/file_io.cpp src/replay_command.cpp src/stress_command.cpp src/render_command.cpp
  DEPS cellframe::common cellframe::cmdbuf cellframe::allocator cellframe::jobs cellframe::gpu_emu cellframe::display cellframe::renderer
       nlohmann_json::nlohmann_json)

add_executable(cellframe src/main.cpp)
target_link_libraries(cellframe PRIVATE cellframe::app CLI11::CLI11 cellframe_warnings)
target_link_libraries(cellframe PRIVATE cellframe_bench_jobs cellframe_bench_raster cellframe_bench_alloc cellframe_bench_frame)  # `cellframe bench jobs|raster|alloc|frame` (bench/)
target_compile_definitions(cellframe PRIVATE CELLFRAME_VERSION="${PROJECT_VERSION}")
