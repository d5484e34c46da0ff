# gpu_emu: the emulated RSX — memory (local, IO-mapped main memory, labels, reports), the FIFO
# and command processor with its back end, faults, watchdog and the timing model's clock.
cellframe_module(gpu_emu
  SOURCES src/memory.cpp src/rsx.cpp src/front_end.cpp src/method_handlers.cpp src/back_end.cpp src/draw_state.cpp src/rasterizer.cpp src/setup.cpp src/bin.cpp src/tile_pool.cpp src/raster_tile.cpp src/raster_tile_avx2.cpp src/rop.cpp src/texture.cpp src/blit.cpp src/zcull.cpp
  DEPS cellframe::common cellframe::cmdbuf)
# The rasterizer's SIMD and general paths (and any thread count) must write the same bits whatever
# -march a build uses: no fused multiply-add that the source does not spell out.
target_compile_options(cellframe_gpu_emu PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-ffp-contract=off>)
