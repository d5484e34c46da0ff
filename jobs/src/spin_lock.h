// A test-and-test-and-set lock for critical sections of a few instructions, and the CPU hint
// used by every spin loop of the module.
#pragma once

#include <atomic>
#include <cstdint>
#include <thread>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace cf::jobs::detail {

inline void cpuRelax() {
#if defined(__x86_64__) || defined(__i386__)
    _mm_pause();
#elif defined(__aarch64__)
    asm volatile("yield" ::: "memory");
#endif
}

// Linux futex on an atomic word, with an optional timeout (0 = none). Returns false only when
// the timeout expired; a wake, a changed value or a signal return true.
bool futexWait(std::atomic<uint32_t>& word, uint32_t expected, uint64_t timeoutNs);
void futexWake(std::atomic<uint32_t>& word, int count);

class SpinLock {
public:
    bool tryLock() {
        return !m_locked.load(std::memory_order_relaxed) && !m_locked.exchange(true, std::memory_order_acquire);
    }
    void lock() {
        for (int spins = 0; !tryLock(); ++spins) {
            // On an oversubscribed machine the holder may be preempted: let it run.
            if (spins >= 64) {
                std::this_thread::yield();
                spins = 0;
            } else {
                cpuRelax();
            }
        }
    }
    void unlock() { m_locked.store(false, std::memory_order_release); }
    bool locked() const { return m_locked.load(std::memory_order_relaxed); }

private:
    std::atomic<bool> m_locked{false};
};

class SpinLockGuard {
public:
    explicit SpinLockGuard(SpinLock& l) : m_lock(l) { m_lock.lock(); }
    ~SpinLockGuard() { m_lock.unlock(); }
    SpinLockGuard(const SpinLockGuard&) = delete;
    SpinLockGuard& operator=(const SpinLockGuard&) = delete;

private:
    SpinLock& m_lock;
};

}  // namespace cf::jobs::detail
