# display: the one display-list runner — the PPU main list (slots, epilogues, frame start and
# end), the slot publish, the guarantee of progress, the label map, the reuse checker hook, the
# frame loop — and the synthetic stress workload (docs/ARCHITECTURE.md, docs/ALLOCATOR.md).
cellframe_module(display
  SOURCES src/runner.cpp src/testing/synthetic.cpp
  DEPS cellframe::common cellframe::cmdbuf cellframe::allocator cellframe::jobs cellframe::gpu_emu)
