#include "scheduler.h"

#include <array>

#include "common/check.h"

namespace cf::jobs::detail {
namespace {

// One queue for everyone. Every SPU takes its consumer lock, so pops serialise.
class FifoScheduler final : public Scheduler {
public:
    void push(JobRecord* job, int) override { m_queue.push(job); }
    JobRecord* pop(int, PopInfo&) override { return m_queue.pop(); }
    bool maybeHasWork() const override { return m_queue.maybeNonEmpty(); }

private:
    JobQueue m_queue;
};

// A FIFO per priority level, highest first.
class PriorityScheduler final : public Scheduler {
public:
    void push(JobRecord* job, int) override { m_queues[static_cast<int>(job->priority)].push(job); }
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

// A queue per SPU plus an inbox for submissions from outside the pool. Jobs submitted or
// released by a job go to its SPU's queue. An SPU takes from its own queue, then a batch from
// the inbox, then steals a batch from another SPU; batches keep the shared cache lines cold.
class StealingScheduler final : public Scheduler {
public:
    explicit StealingScheduler(int spus) : m_spus(spus), m_queues(static_cast<size_t>(spus)) {}

    void push(JobRecord* job, int fromSpu) override {
        if (fromSpu >= 0)
            m_queues[static_cast<size_t>(fromSpu)].queue.push(job);
        else
            m_inbox.push(job);
    }

    JobRecord* pop(int spu, PopInfo& info) override {
        JobRecord* r = nullptr;
        Slot& own = m_queues[static_cast<size_t>(spu)];
        if (own.queue.tryPop(r)) return r;
        if ((r = takeBatch(m_inbox, kInboxBatch, true, own, info)) != nullptr) return r;
        // Steal, starting at a different victim each time so thieves spread out.
        uint32_t& seed = own.victimSeed;
        seed = seed * 1664525u + 1013904223u;
        const int start = static_cast<int>((seed >> 16) % static_cast<uint32_t>(m_spus));
        for (int k = 0; k < m_spus; ++k) {
            const int v = (start + k) % m_spus;
            if (v == spu) continue;
            if ((r = takeBatch(m_queues[static_cast<size_t>(v)].queue, kStealBatch, false, own, info)) != nullptr) {
                info.stolen = true;
                return r;
            }
        }
        // The own queue may have been busy with a thief: one blocking attempt before giving up.
        return own.queue.pop();
    }

    bool maybeHasWork() const override {
        if (m_inbox.maybeNonEmpty()) return true;
        for (const Slot& s : m_queues)
            if (s.queue.maybeNonEmpty()) return true;
        return false;
    }

private:
    static constexpr uint32_t kInboxBatch = 4;
    static constexpr uint32_t kStealBatch = 4;

    struct alignas(64) Slot {
        JobQueue queue;
        uint32_t victimSeed = 0x9E3779B9u;  // written only by the owning SPU
    };
    static_assert(sizeof(Slot) % 64 == 0, "each SPU's queue sits on its own cache lines");

    // Takes up to `max` jobs from `from`: returns the first, queues the rest on `own`.
    static JobRecord* takeBatch(JobQueue& from, uint32_t max, bool block, Slot& own, PopInfo& info) {
        JobRecord* first = nullptr;
        JobRecord* last = nullptr;
        const uint32_t n = from.popBatch(max, block, first, last);
        if (n == 0) return nullptr;
        if (n > 1) {
            own.queue.pushChain(first->next.load(std::memory_order_relaxed), last);
            info.movedWork = true;
        }
        return first;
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
