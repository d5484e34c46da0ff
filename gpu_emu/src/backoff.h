// Waiting without burning a core: spin briefly (the common case is a short wait), then yield,
// then sleep with a growing period capped at 1 ms.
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
            if (m_sleepUs < 1000) m_sleepUs *= 2;
        }
        ++m_step;
    }

private:
    static constexpr uint32_t kSpins = 64;
    static constexpr uint32_t kYields = 64;
    uint32_t m_step = 0;
    uint32_t m_sleepUs = 10;
};

}  // namespace cf::gpu
