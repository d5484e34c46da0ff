// JobChain: an ordered list of jobs with sync points, as a SPURS job chain is a list of JOB
// commands separated by SYNC and GUARD commands.
//
//   chain.add(a).add(b).sync().add(c).guard(ready).add(d);
//
// Jobs between two sync points may run concurrently on any SPUs; every job before a sync point
// finishes before any job after it starts. guard(counter) is a sync point that also waits for
// `counter` to reach zero (SPURS's GUARD, notified here by whoever holds the counter).
//
// If a job fails, the jobs after the next sync point are skipped and wait() rethrows the error.
//
// Threads: build and run a chain from one thread at a time. run() may be called again once the
// previous run is done(); the chain keeps its descriptors, so it runs again as it was built.
// The chain must outlive its run (wait() before destroying it).
#pragma once

#include <cstddef>
#include <deque>
#include <exception>
#include <vector>

#include "jobs/counter.h"
#include "jobs/job.h"

namespace cf::jobs {

class SpuPool;

class JobChain {
public:
    JobChain() = default;
    JobChain(const JobChain&) = delete;
    JobChain& operator=(const JobChain&) = delete;
    ~JobChain();

    // Appends a job to the current segment.
    JobChain& add(JobDesc job);
    // Ends the current segment: everything before finishes before anything after starts.
    JobChain& sync();
    // A sync point that also waits for `guard` to reach zero. `guard` must outlive the runs.
    JobChain& guard(DependencyCounter& guard);

    size_t jobCount() const;
    size_t segmentCount() const { return m_segments.size(); }

    // Submits every job of the chain to `pool` and returns without waiting. CHECKs done().
    void run(SpuPool& pool);
    // Blocks (not from inside a job) until the run finishes; rethrows the first error.
    void wait();
    std::exception_ptr waitNoThrow();
    // True when no run is in progress.
    bool done() const;

private:
    struct Segment {
        std::vector<JobDesc> jobs;
        DependencyCounter* guard = nullptr;  // wait for this too before the segment starts
    };
    Segment& open();

    std::vector<Segment> m_segments;
    std::deque<DependencyCounter> m_counters;  // one per segment and guard; deque keeps them in place
    DependencyCounter* m_last = nullptr;       // the counter of the run's last segment
};

}  // namespace cf::jobs
