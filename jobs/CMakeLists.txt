# jobs: the SPU worker pool. Empty until its issue lands (see README "Status").
cellframe_module(jobs DEPS cellframe::common)
