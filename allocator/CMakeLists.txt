# allocator: fence-guarded blocks, ring, double buffer. Empty until its issue lands.
cellframe_module(allocator DEPS cellframe::common cellframe::cmdbuf)
