// The pool's internal form of a job, and the allocator that recycles them.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <exception>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "jobs/counter.h"
#include "jobs/job.h"
#include "jobs/spu_pool.h"
#include "spin_lock.h"

namespace cf::jobs::detail {

// Intrusive link for queues, counter wait lists and free lists.
struct QueueNode {
    std::atomic<QueueNode*> next{nullptr};
};

// Everything an empty job touches sits in the first cache line; the descriptor's cold parts
// (name, DMA lists, sizes) follow and are read only when kCold is set.
struct alignas(64) JobRecord : QueueNode {
    static constexpr uint8_t kCold = 1;      // name, DMA lists or local-store sizes are set
    static constexpr uint8_t kUpstream = 2;  // skip: `upstream` holds the dependency's error

    DependencyCounter* signal = nullptr;
    JobEntry entry;
    uint8_t flags = 0;
    ExecMode mode = ExecMode::kDirect;  // resolved: kStrict or kDirect
    Priority priority = Priority::kNormal;

    alignas(64) SpuPool* pool = nullptr;
    std::exception_ptr upstream;
    std::string name;
    std::vector<DmaInput> inputs;
    std::vector<DmaOutput> outputs;
    LocalStoreSizes localStore;

    // Back to the state of a fresh record, keeping the cold containers' storage.
    void clear() {
        entry.reset();
        signal = nullptr;
        if (flags & (kCold | kUpstream)) {
            upstream = nullptr;
            name.clear();
            inputs.clear();
            outputs.clear();
            if (inputs.capacity() > 256) std::vector<DmaInput>().swap(inputs);
            if (outputs.capacity() > 256) std::vector<DmaOutput>().swap(outputs);
            localStore = {};
        }
        flags = 0;
    }
};
static_assert(sizeof(QueueNode) + sizeof(DependencyCounter*) + sizeof(JobEntry) + 3 <= 64,
              "the hot part of a JobRecord must fit in one cache line");
static_assert(alignof(JobRecord) == 64, "JobRecords start on a cache line");

inline JobRecord* asRecord(QueueNode* n) { return static_cast<JobRecord*>(n); }

// Recycles JobRecords without touching the heap in steady state. Each SPU keeps a private stack
// of free records; surplus moves in batches to a shared list, from which outside submitters refill
// a stack of their own under a spin lock (uncontended with a single PPU thread). The stacks are
// arrays of pointers, not lists threaded through the records: taking a record reads the array,
// not the previous record, so a run of allocations does not chase cache misses one by one.
class RecordPool {
public:
    explicit RecordPool(int spus);
    RecordPool(const RecordPool&) = delete;
    RecordPool& operator=(const RecordPool&) = delete;

    // `spu` is the calling SPU, or -1 for any other thread.
    JobRecord* allocate(int spu);
    // Only SPU threads free records (after running them).
    void release(int spu, JobRecord* r);

private:
    static constexpr uint32_t kBatch = 64;
    static constexpr uint32_t kPrefetchAhead = 4;

    using Batch = std::array<JobRecord*, kBatch>;
    struct Stack {
        JobRecord* items[2 * kBatch];
        uint32_t count = 0;
        JobRecord* pop() {
            JobRecord* r = items[--count];
            // The next records were last written by another SPU, most likely: start fetching them
            // now, while this one is filled in.
            if (count > kPrefetchAhead) __builtin_prefetch(items[count - 1 - kPrefetchAhead], 1);
            return r;
        }
    };
    struct alignas(64) Local {
        Stack stack;
    };
    static_assert(sizeof(Local) % 64 == 0, "per-SPU free stacks sit on their own cache lines");

    void refill(Stack& s);  // a batch from the shared list, or a new slab

    std::vector<Local> m_local;
    alignas(64) SpinLock m_externalLock;
    Stack m_external;
    alignas(64) std::mutex m_sharedMutex;
    std::vector<Batch> m_shared;
    std::vector<std::unique_ptr<JobRecord[]>> m_slabs;
};

}  // namespace cf::jobs::detail
