# allocator: fence-guarded blocks, ring, double buffer behind one interface, the sub-list writer
# and the block-reuse checker (docs/ALLOCATOR.md). Links only common and cmdbuf: fences are read
# through FenceLabels, which the glue implements over the RSX.
cellframe_module(allocator
  SOURCES src/allocator.cpp src/fenced_blocks.cpp src/frame_memory.cpp src/checker.cpp
  DEPS cellframe::common cellframe::cmdbuf)
