# gpu_emu: the emulated RSX — memory (local, IO-mapped main memory, labels, reports), the FIFO
# and command processor with its back end, faults, watchdog and the timing model's clock.
cellframe_module(gpu_emu
  SOURCES src/memory.cpp src/rsx.cpp src/draw_state.cpp src/rasterizer.cpp src/texture.cpp src/blit.cpp
  DEPS cellframe::common cellframe::cmdbuf)
