# jobs: the SPU worker pool — job descriptors with DMA lists and a 256 KB local store, dependency
# counters and job chains, three scheduling strategies (docs/JOBS.md).
cellframe_module(jobs
  SOURCES src/counter.cpp src/dma.cpp src/job_chain.cpp src/local_store.cpp src/scheduler.cpp src/spu_pool.cpp
  DEPS cellframe::common)
