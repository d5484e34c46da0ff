// Waiting without burning a core: spin briefly (the common case is a short wait), then sleep
// with a growing period capped at kMaxSleepUs.
#pragma once

#include <chrono>
#include <cstdint>
#include <thread>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace cf::gpu {

class Backoff {
public:
    void pause() {
        if (m_step < kSpins) {
#if defined(__x86_64__) || defined(__i386__)
            _mm_pause();
#endif
        } else if (m_step < kSpins + kYields) {
            std::this_thread::yield();
        } else {
            std::this_thread::sleep_for(std::chrono::microseconds(m_sleepUs));
            if (m_sleepUs < kMaxSleepUs) m_sleepUs *= 2;
        }
        ++m_step;
    }

private:
    static constexpr uint32_t kSpins = 64;
    // No yields: on a loaded host sched_yield hands the core to another process for a whole
    // time slice (milliseconds), while a short sleep wakes on time and preempts it.
    static constexpr uint32_t kYields = 0;
    // The longest sleep, and so the latency with which a spinning front end sees a patched slot
    // or tail: SPU-fed lists hand the RSX a chunk at a time, and a millisecond a chunk would
    // throttle a small block pool to the sleep (docs/ALLOCATOR.md "Streaming").
    static constexpr uint32_t kMaxSleepUs = 64;
    uint32_t m_step = 0;
    uint32_t m_sleepUs = 10;
};

}  // namespace cf::gpu
