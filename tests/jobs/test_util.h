// Helpers shared by the jobs tests: gates that hold SPUs, and the parameter sweep.
#pragma once

#include <atomic>
#include <string>
#include <vector>

#include "jobs/spu_pool.h"

namespace cf::jobs::testing {

inline const std::vector<Strategy>& allStrategies() {
    static const std::vector<Strategy> kAll = {Strategy::kFifo, Strategy::kWorkStealing, Strategy::kPriority};
    return kAll;
}

// A flag a job blocks on (futex wait, no spinning) until the test opens it.
class Gate {
public:
    void open() {
        m_open.store(true, std::memory_order_release);
        m_open.notify_all();
    }
    void waitOpen() const {
        while (!m_open.load(std::memory_order_acquire)) m_open.wait(false, std::memory_order_acquire);
    }

private:
    std::atomic<bool> m_open{false};
};

// Counts arrivals; the test blocks until `n` have arrived.
class Arrivals {
public:
    void arrive() {
        m_count.fetch_add(1, std::memory_order_acq_rel);
        m_count.notify_all();
    }
    void waitFor(int n) const {
        for (int c = m_count.load(std::memory_order_acquire); c < n; c = m_count.load(std::memory_order_acquire))
            m_count.wait(c, std::memory_order_acquire);
    }
    int count() const { return m_count.load(std::memory_order_acquire); }

private:
    std::atomic<int> m_count{0};
};

// Holds SPUs busy with jobs that block on a gate until the test opens it.
struct SpuHold {
    Gate gate;
    Arrivals started;
    DependencyCounter done;  // signalled by every holder once released

    // Occupies `n` SPUs of `pool`; returns once all `n` holders run. A holder can only be taken by
    // an SPU that is not already holding, so `n` holders end up on `n` different SPUs.
    void hold(SpuPool& pool, int n) {
        for (int i = 0; i < n; ++i) {
            pool.submit({.name = "holder", .entry = [this] {
                             started.arrive();
                             gate.waitOpen();
                         }},
                        {.signal = &done});
        }
        started.waitFor(n);
    }
    void release() {
        gate.open();
        done.wait();
    }
};

}  // namespace cf::jobs::testing
