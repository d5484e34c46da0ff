#include "jobs/counter.h"

#include <chrono>
#include <thread>

#include "common/check.h"
#include "job_record.h"
#include "jobs/spu_pool.h"
#include "spin_lock.h"

namespace cf::jobs {
namespace {

// How long wait() spins before it sleeps: long enough to catch a fork/join of small jobs
// without a futex round trip, short enough not to matter when the wait is long.
constexpr auto kWaitSpin = std::chrono::microseconds(30);

constexpr bool isDone(uint32_t s, uint32_t countMask, uint32_t released) {
    return (s & countMask) == 0 && (s & released) != 0;
}

}  // namespace

DependencyCounter::~DependencyCounter() {
    // A release may still be finishing on another thread; none touches the counter after
    // kReleased is set.
    uint32_t s = m_state.load(std::memory_order_acquire);
    while ((s & kCountMask) == 0 && (s & kReleased) == 0) {
        detail::cpuRelax();
        s = m_state.load(std::memory_order_acquire);
    }
    CHECK_MSG((s & kCountMask) == 0,
              "DependencyCounter destroyed with " << (s & kCountMask) << " pending units (jobs still use it)");
    std::lock_guard lock(m_mutex);
    CHECK_MSG(m_waiters == nullptr, "DependencyCounter destroyed while jobs wait on it");
}

void DependencyCounter::add(uint32_t n) {
    if (n == 0) return;
    const uint32_t prev = m_state.fetch_add(n, std::memory_order_acq_rel);
    CHECK_MSG((prev & kCountMask) + uint64_t{n} <= kCountMask, "DependencyCounter overflow");
    // Back from zero: a new round. Until the flag is cleared the count is non-zero, which already
    // reads as "not done", and it cannot fall to zero again before this add's work is queued.
    if ((prev & kReleased) != 0) m_state.fetch_and(~kReleased, std::memory_order_acq_rel);
}

void DependencyCounter::signal() { signalMany(1); }

void DependencyCounter::signalMany(uint32_t n) {
    uint32_t s = m_state.load(std::memory_order_relaxed);
    for (;;) {
        CHECK_MSG((s & kCountMask) >= n, "DependencyCounter::signal() below zero");
        uint32_t next = s - n;
        const bool zero = (next & kCountMask) == 0;
        if (zero) {
            CHECK_MSG((next & kReleasingMask) != kReleasingMask, "DependencyCounter: too many releases in flight");
            next += kReleasingOne;
        }
        if (m_state.compare_exchange_weak(s, next, std::memory_order_acq_rel, std::memory_order_relaxed)) {
            if (zero) release();
            return;
        }
    }
}

void DependencyCounter::setError(std::exception_ptr error) {
    if (!error) return;
    {
        std::lock_guard lock(m_mutex);
        if (!m_error) m_error = std::move(error);
    }
    m_state.fetch_or(kError, std::memory_order_acq_rel);
}

bool DependencyCounter::park(detail::JobRecord* first, std::exception_ptr& upstream) {
    std::lock_guard lock(m_mutex);
    if ((m_state.load(std::memory_order_acquire) & kCountMask) == 0) {
        upstream = m_error;
        return false;
    }
    for (detail::QueueNode* n = first; n != nullptr;) {
        detail::QueueNode* next = n->next.load(std::memory_order_relaxed);
        n->next.store(m_waiters, std::memory_order_relaxed);
        m_waiters = detail::asRecord(n);
        n = next;
    }
    return true;
}

void DependencyCounter::release() {
    detail::QueueNode* list = nullptr;
    std::exception_ptr error;
    {
        std::lock_guard lock(m_mutex);
        // Added to again since the count reached zero: the jobs wait for the next zero.
        if ((m_state.load(std::memory_order_acquire) & kCountMask) == 0) {
            list = m_waiters;
            m_waiters = nullptr;
            if (list != nullptr) error = m_error;
        }
    }
    // The wait list is last-in first-out; hand the jobs over in submission order.
    detail::QueueNode* ordered = nullptr;
    while (list != nullptr) {
        detail::QueueNode* next = list->next.load(std::memory_order_relaxed);
        list->next.store(ordered, std::memory_order_relaxed);
        ordered = list;
        list = next;
    }
    // Consecutive jobs of one pool go to it as one list: one publication, at most one wake-up.
    while (ordered != nullptr) {
        detail::JobRecord* first = detail::asRecord(ordered);
        detail::JobRecord* last = first;
        uint32_t count = 1;
        for (detail::QueueNode* n = last->next.load(std::memory_order_relaxed);
             n != nullptr && detail::asRecord(n)->pool == first->pool; n = n->next.load(std::memory_order_relaxed)) {
            last = detail::asRecord(n);
            ++count;
        }
        ordered = last->next.load(std::memory_order_relaxed);
        first->pool->enqueueReleased(first, last, count, error);
    }
    // Leave, publishing completion if this is the last release and the count is still zero.
    // Nothing of the counter is touched after this exchange except the futex wake, which only
    // uses the address.
    uint32_t s = m_state.load(std::memory_order_relaxed);
    for (;;) {
        uint32_t next = s - kReleasingOne;
        const bool publish = (next & (kCountMask | kReleasingMask)) == 0;
        if (publish) next = (next & ~kSleeper) | kReleased;
        if (m_state.compare_exchange_weak(s, next, std::memory_order_acq_rel, std::memory_order_relaxed)) {
            if (publish && (s & kSleeper) != 0) m_state.notify_all();
            return;
        }
    }
}

void DependencyCounter::wait() {
    if (std::exception_ptr e = waitNoThrow()) std::rethrow_exception(e);
}

std::exception_ptr DependencyCounter::waitNoThrow() {
    if (SpuPool::currentSpu() >= 0) return SpuPool::helpUntilDone(*this);
    uint32_t s = m_state.load(std::memory_order_acquire);
    if (!isDone(s, kCountMask, kReleased)) {
        const auto start = std::chrono::steady_clock::now();
        for (uint32_t i = 1;; ++i) {
            detail::cpuRelax();
            s = m_state.load(std::memory_order_acquire);
            if (isDone(s, kCountMask, kReleased)) break;
            if ((i & 63) == 0) {
                if (std::chrono::steady_clock::now() - start > kWaitSpin) break;
                std::this_thread::yield();
            }
        }
        while (!isDone(s, kCountMask, kReleased)) {
            if ((s & kSleeper) == 0) {
                if (!m_state.compare_exchange_weak(s, s | kSleeper, std::memory_order_acq_rel,
                                                   std::memory_order_acquire))
                    continue;
                s |= kSleeper;
            }
            m_state.wait(s, std::memory_order_acquire);
            s = m_state.load(std::memory_order_acquire);
        }
    }
    if ((s & kError) == 0) return nullptr;
    std::lock_guard lock(m_mutex);
    return m_error;
}

bool DependencyCounter::done() const { return isDone(m_state.load(std::memory_order_acquire), kCountMask, kReleased); }

uint32_t DependencyCounter::pending() const { return m_state.load(std::memory_order_acquire) & kCountMask; }

std::exception_ptr DependencyCounter::error() const {
    std::lock_guard lock(m_mutex);
    return m_error;
}

void DependencyCounter::reset() {
    CHECK_MSG(done(), "DependencyCounter::reset() while work is pending");
    std::lock_guard lock(m_mutex);
    m_error = nullptr;
    m_state.fetch_and(~kError, std::memory_order_acq_rel);
}

}  // namespace cf::jobs
