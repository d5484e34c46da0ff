// The three scheduling strategies behind one small interface.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "job_queue.h"
#include "jobs/spu_pool.h"

namespace cf::jobs::detail {

class Scheduler {
public:
    virtual ~Scheduler() = default;
    // Queues first..last, linked through `next` in submission order, with as few publications as
    // the strategy allows (one per queue touched). `fromSpu` is the pushing SPU, or -1 for a
    // thread outside the pool.
    virtual void push(JobRecord* first, JobRecord* last, int fromSpu) = 0;
    struct PopInfo {
        bool stolen = false;     // the job came from another SPU's queue
        bool movedWork = false;  // more jobs were moved to `spu`'s queue: others may steal them
    };
    // The next job for `spu`, or null.
    virtual JobRecord* pop(int spu, PopInfo& info) = 0;
    // False only when every queue is empty (see JobQueue::maybeNonEmpty).
    virtual bool maybeHasWork() const = 0;
};

std::unique_ptr<Scheduler> makeScheduler(Strategy strategy, int spus);

}  // namespace cf::jobs::detail
