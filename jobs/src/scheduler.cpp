#include "scheduler.h"

#include <algorithm>
#include <array>
#include <memory>

#include "common/check.h"

namespace cf::jobs::detail {
namespace {

// One queue for everyone. Every SPU takes its consumer lock, so pops serialise.
class FifoScheduler final : public Scheduler {
public:
    void push(JobRecord* first, JobRecord* last, int) override { m_queue.pushChain(first, last); }
    JobRecord* pop(int, PopInfo&) override { return m_queue.pop(); }
    bool maybeHasWork() const override { return m_queue.maybeNonEmpty(); }

private:
    JobQueue m_queue;
};

// A FIFO per priority level, highest first.
class PriorityScheduler final : public Scheduler {
public:
    void push(JobRecord* first, JobRecord* last, int) override {
        if (first == last) {
            m_queues[static_cast<int>(first->priority)].push(first);
            return;
        }
        // One chain per level, each in submission order.
        std::array<JobRecord*, kPriorityLevels> heads{}, tails{};
        for (JobRecord* r = first;;) {
            JobRecord* next = r == last ? nullptr : asRecord(r->next.load(std::memory_order_relaxed));
            const int level = static_cast<int>(r->priority);
            if (tails[level] != nullptr) tails[level]->next.store(r, std::memory_order_relaxed);
            else heads[level] = r;
            tails[level] = r;
            if (next == nullptr) break;
            r = next;
        }
        for (int level = 0; level < kPriorityLevels; ++level)
            if (heads[level] != nullptr) m_queues[level].pushChain(heads[level], tails[level]);
    }
    JobRecord* pop(int, PopInfo&) override {
        for (JobQueue& q : m_queues)
            if (JobRecord* r = q.pop()) return r;
        return nullptr;
    }
    bool maybeHasWork() const override {
        for (const JobQueue& q : m_queues)
            if (q.maybeNonEmpty()) return true;
        return false;
    }

private:
    std::array<JobQueue, kPriorityLevels> m_queues;
};

// An SPU's own queue under work stealing: a ring of job pointers under a spin lock, grown (by
// doubling) when full. Only the owning SPU pushes; it pops the newest job, thieves take the
// oldest. Newest first is what oneTBB does too: a job that waits for the children it just
// submitted runs those before older work, so waits inside jobs nest only as deep as the jobs' own
// recursion. An array rather than a list: popping a run of jobs reads consecutive pointers, not
// one record after another.
class OwnerDeque {
public:
    OwnerDeque() : m_ring(std::make_unique<JobRecord*[]>(kInitialCapacity)), m_mask(kInitialCapacity - 1) {}

    // Owner only. Queues first..last so that they pop in chain order.
    void pushChain(JobRecord* first, JobRecord* last) {
        uint32_t n = 1;
        for (const JobRecord* r = first; r != last; r = asRecord(r->next.load(std::memory_order_relaxed))) ++n;
        SpinLockGuard guard(m_lock);
        const uint32_t top = m_top.load(std::memory_order_relaxed);
        const uint32_t bottom = m_bottom.load(std::memory_order_relaxed);
        while (m_mask + 1 - (bottom - top) < n) grow(top, bottom);
        // The newest slot (popped first) gets `first`.
        uint32_t slot = bottom + n;
        for (JobRecord* r = first;; r = asRecord(r->next.load(std::memory_order_relaxed))) {
            m_ring[--slot & m_mask] = r;
            if (r == last) break;
        }
        // Sequentially consistent, like JobQueue::push: half of the wake-up handshake.
        m_bottom.store(bottom + n, std::memory_order_seq_cst);
    }

    // Owner only: the newest job, or null.
    JobRecord* popNewest() {
        if (!maybeNonEmpty()) return nullptr;
        SpinLockGuard guard(m_lock);
        const uint32_t top = m_top.load(std::memory_order_relaxed);
        uint32_t bottom = m_bottom.load(std::memory_order_relaxed);
        if (bottom == top) return nullptr;
        --bottom;
        m_bottom.store(bottom, std::memory_order_relaxed);
        // The next pops take the jobs below: fetch their records while this one runs.
        if (bottom - top > kPrefetchAhead) __builtin_prefetch(m_ring[(bottom - 1 - kPrefetchAhead) & m_mask]);
        if (bottom != top) __builtin_prefetch(m_ring[(bottom - 1) & m_mask]);
        return m_ring[bottom & m_mask];
    }

    // Thieves: the oldest jobs, as a chain linked through `next`: all of them when at most
    // kWholeSteal are queued, else half, at most `max`.
    uint32_t stealOldest(uint32_t max, bool block, JobRecord*& first, JobRecord*& last) {
        if (!maybeNonEmpty()) return 0;
        if (block)
            m_lock.lock();
        else if (!m_lock.tryLock())
            return 0;
        const uint32_t top = m_top.load(std::memory_order_relaxed);
        const uint32_t queued = m_bottom.load(std::memory_order_relaxed) - top;
        // A short queue is taken whole, so the jobs of a batch from the inbox stay in order on
        // one SPU (code that claims memory in submission order, as a ring allocator's writers
        // do, relies on it); from a long one, half, so owner and thief both keep a share.
        const uint32_t n = queued <= kWholeSteal ? queued : std::min(max, (queued + 1) / 2);
        // A chain pushed together lies newest-first from its last slot down (see pushChain), so
        // the slots are read top-down: a stolen chain keeps its order.
        first = last = nullptr;
        for (uint32_t i = n; i-- > 0;) {
            JobRecord* r = m_ring[(top + i) & m_mask];
            if (last != nullptr) last->next.store(r, std::memory_order_relaxed);
            else first = r;
            last = r;
        }
        m_top.store(top + n, std::memory_order_relaxed);
        m_lock.unlock();
        return n;
    }

    // Never false while a job is queued (the indices are written under the lock, the bottom with
    // a sequentially consistent store).
    bool maybeNonEmpty() const {
        return m_bottom.load(std::memory_order_seq_cst) != m_top.load(std::memory_order_seq_cst);
    }

private:
    static constexpr uint32_t kInitialCapacity = 1024;  // a power of two
    static constexpr uint32_t kPrefetchAhead = 4;
    static constexpr uint32_t kWholeSteal = 4;

    // Doubles the ring (lock held). Indices run on modulo 2^32, a multiple of every capacity, so a
    // job keeps its index and only its slot changes.
    void grow(uint32_t top, uint32_t bottom) {
        const uint32_t capacity = m_mask + 1;
        CHECK_MSG(capacity <= (1u << 30), "an SPU's queue holds more than 2^30 jobs");
        auto bigger = std::make_unique<JobRecord*[]>(size_t{capacity} * 2);
        const uint32_t mask = capacity * 2 - 1;
        for (uint32_t i = top; i != bottom; ++i) bigger[i & mask] = m_ring[i & m_mask];
        m_ring = std::move(bigger);
        m_mask = mask;
    }

    SpinLock m_lock;
    std::atomic<uint32_t> m_top{0};     // the oldest job; advanced by thieves
    std::atomic<uint32_t> m_bottom{0};  // one past the newest
    std::unique_ptr<JobRecord*[]> m_ring;  // under m_lock
    uint32_t m_mask;                       // capacity - 1, under m_lock
};

// A queue per SPU plus an inbox for submissions from outside the pool. Jobs submitted or
// released by a job go to its SPU's queue. An SPU takes from its own queue (newest first), then a
// batch from the inbox, then steals a batch (half of the victim's queue, its oldest jobs) from
// another SPU; batches keep the shared cache lines cold.
class StealingScheduler final : public Scheduler {
public:
    explicit StealingScheduler(int spus) : m_spus(spus), m_queues(static_cast<size_t>(spus)) {}

    void push(JobRecord* first, JobRecord* last, int fromSpu) override {
        if (fromSpu < 0)
            m_inbox.pushChain(first, last);
        else
            m_queues[static_cast<size_t>(fromSpu)].deque.pushChain(first, last);
    }

    JobRecord* pop(int spu, PopInfo& info) override {
        JobRecord* r = nullptr;
        Slot& own = m_queues[static_cast<size_t>(spu)];
        if ((r = own.deque.popNewest()) != nullptr) return r;
        if ((r = takeBatch(m_inbox, kInboxBatch, true, own, info)) != nullptr) return r;
        // Steal, starting at a different victim each time so thieves spread out.
        uint32_t& seed = own.victimSeed;
        seed = seed * 1664525u + 1013904223u;
        const int start = static_cast<int>((seed >> 16) % static_cast<uint32_t>(m_spus));
        for (int k = 0; k < m_spus; ++k) {
            const int v = (start + k) % m_spus;
            if (v == spu) continue;
            if ((r = steal(m_queues[static_cast<size_t>(v)], false, own, info)) != nullptr) {
                info.stolen = true;
                return r;
            }
        }
        return nullptr;
    }

    bool maybeHasWork() const override {
        if (m_inbox.maybeNonEmpty()) return true;
        for (const Slot& s : m_queues)
            if (s.deque.maybeNonEmpty()) return true;
        return false;
    }

private:
    static constexpr uint32_t kInboxBatch = 4;
    // A thief takes half of a victim's queue, up to this many: with a long queue it then runs a
    // while without touching the victim's cache lines again.
    static constexpr uint32_t kStealBatch = 32;

    struct alignas(64) Slot {
        OwnerDeque deque;
        uint32_t victimSeed = 0x9E3779B9u;  // written only by the owning SPU
    };
    static_assert(sizeof(Slot) % 64 == 0, "each SPU's queue sits on its own cache lines");

    // Keeps the first of `n` jobs first..last and queues the rest on `own`, to run next.
    static JobRecord* keepFirst(uint32_t n, JobRecord* first, JobRecord* last, Slot& own, PopInfo& info) {
        if (n > 1) {
            own.deque.pushChain(asRecord(first->next.load(std::memory_order_relaxed)), last);
            info.movedWork = true;
        }
        return first;
    }

    // Takes up to `max` jobs from `from`: returns the first, queues the rest on `own`.
    static JobRecord* takeBatch(JobQueue& from, uint32_t max, bool block, Slot& own, PopInfo& info) {
        JobRecord* first = nullptr;
        JobRecord* last = nullptr;
        const uint32_t n = from.popBatch(max, block, first, last);
        return n == 0 ? nullptr : keepFirst(n, first, last, own, info);
    }

    static JobRecord* steal(Slot& victim, bool block, Slot& own, PopInfo& info) {
        JobRecord* first = nullptr;
        JobRecord* last = nullptr;
        const uint32_t n = victim.deque.stealOldest(kStealBatch, block, first, last);
        return n == 0 ? nullptr : keepFirst(n, first, last, own, info);
    }

    const int m_spus;
    JobQueue m_inbox;
    std::vector<Slot> m_queues;
};

}  // namespace

std::unique_ptr<Scheduler> makeScheduler(Strategy strategy, int spus) {
    switch (strategy) {
        case Strategy::kFifo: return std::make_unique<FifoScheduler>();
        case Strategy::kWorkStealing: return std::make_unique<StealingScheduler>(spus);
        case Strategy::kPriority: return std::make_unique<PriorityScheduler>();
    }
    CHECK_MSG(false, "unknown strategy " << static_cast<int>(strategy));
    return nullptr;
}

}  // namespace cf::jobs::detail
