// DependencyCounter: a count of unfinished work that jobs decrement and anyone can wait on.
//
// SpuPool::submit(job, {.signal = &c}) adds one to `c`, and the job subtracts it when it ends;
// a job submitted with {.waitFor = &c} starts only once `c` has reached zero. Counters are how
// a frame's work becomes a graph (JobChain builds them for you). A counter is reusable: once it
// reached zero, adding to it starts a new round.
//
// Ordering rule: a job waits only for work already added when it is submitted. To build a graph
// in any order, hold the counter with add() first and signal() once everything is submitted.
//
// Errors: when a job that signals the counter fails (throws, breaks a DMA rule, is cancelled, or
// is skipped because its own dependency failed), the counter keeps the first error. wait()
// rethrows it, and jobs waiting on the counter are skipped and pass the same error on, so the
// failure reaches whoever waits at the end of the graph. The error stays until reset().
//
// Threads: every member may be called from any thread. wait() called from inside a job does not
// block its SPU: the SPU runs other queued jobs (its own, the inbox's, stolen ones) until the
// counter reaches zero, as a oneTBB thread does in task_group::wait(). Such a job must wait only
// for work that does not itself wait for that job. A counter must outlive the jobs that use it
// and must be at zero when destroyed.
//
// An SPU publishes the completions of consecutive jobs that signal the same counter together,
// when it moves on to a job with another counter or finds nothing queued, so pending() may lag
// behind the jobs that finished. A job must therefore not block waiting for something that
// needs the counter it signals to reach zero.
#pragma once

#include <atomic>
#include <cstdint>
#include <exception>
#include <mutex>

namespace cf::jobs {

namespace detail {
struct JobRecord;
}

class DependencyCounter {
public:
    DependencyCounter() = default;
    DependencyCounter(const DependencyCounter&) = delete;
    DependencyCounter& operator=(const DependencyCounter&) = delete;
    ~DependencyCounter();

    // Adds `n` units of pending work (at most 2^24 - 1 may be pending).
    void add(uint32_t n = 1);
    // Subtracts one unit; at zero, releases the jobs waiting on the counter and wakes waiters.
    // CHECKs that the count was not already zero.
    void signal();
    // Records `error` (the first one is kept). Call before the signal() it belongs to.
    void setError(std::exception_ptr error);

    // Blocks until the count is zero, spinning briefly and then sleeping (futex), so a waiting
    // PPU thread does not burn a core. On an SPU (inside a job) it runs queued jobs meanwhile
    // instead of sleeping (see above). Rethrows the first recorded error, if any.
    void wait();
    // Like wait(), but returns the error (null when none) instead of throwing.
    std::exception_ptr waitNoThrow();

    // True once the count reached zero and its jobs were released (wait() would not block).
    bool done() const;
    // Pending units right now (a snapshot).
    uint32_t pending() const;
    // The recorded error, or null.
    std::exception_ptr error() const;
    // Clears the recorded error. CHECKs done().
    void reset();

private:
    friend class SpuPool;

    // State word: pending count, releases in flight, flags. Each transition to zero registers a
    // release in the same atomic step; kReleased is published only by the release that finishes
    // last while the count is still zero, so a thread that sees it may destroy the counter: no
    // other thread will touch it again.
    static constexpr uint32_t kCountMask = (1u << 24) - 1;
    static constexpr uint32_t kReleasingOne = 1u << 24;
    static constexpr uint32_t kReleasingMask = 31u << 24;
    static constexpr uint32_t kSleeper = 1u << 29;   // a thread may be blocked in wait()
    static constexpr uint32_t kReleased = 1u << 30;  // count is zero and every release is complete
    static constexpr uint32_t kError = 1u << 31;     // an error is recorded

    void signalMany(uint32_t n);
    void release();
    // Parks the jobs `first`... (linked through `next`, null-terminated, in submission order)
    // until the count reaches zero. Returns false (nothing parked) when it already is, with the
    // counter's error in `upstream`.
    bool park(detail::JobRecord* first, std::exception_ptr& upstream);

    std::atomic<uint32_t> m_state{kReleased};
    mutable std::mutex m_mutex;  // guards m_waiters, m_error and the zero-transition
    detail::JobRecord* m_waiters = nullptr;
    std::exception_ptr m_error;
};

}  // namespace cf::jobs
