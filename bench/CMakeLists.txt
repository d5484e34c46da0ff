# Benchmarks (Google Benchmark and the `cellframe bench` harness) arrive with the modules they
# measure; figures are recorded in docs/PERF.md.

# The emulated RSX's command processor (docs/PERF.md "RSX command processor").
add_executable(cellframe_rsx_bench rsx_fifo_bench.cpp)
target_link_libraries(cellframe_rsx_bench PRIVATE cellframe::gpu_emu benchmark::benchmark cellframe_warnings)
