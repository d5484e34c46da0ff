# renderer: scenes and the Killzone 2 frame as display-list jobs. Empty until its issue lands.
cellframe_module(renderer DEPS cellframe::common cellframe::cmdbuf cellframe::allocator cellframe::jobs cellframe::gpu_emu)
