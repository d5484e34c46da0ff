# gpu_emu: the emulated RSX. Empty until its issue lands.
cellframe_module(gpu_emu DEPS cellframe::common cellframe::cmdbuf)
