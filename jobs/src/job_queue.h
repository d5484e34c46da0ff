// JobQueue: an unbounded intrusive FIFO. Any number of threads push without locks (one atomic
// exchange: D. Vyukov's intrusive MPSC queue); the consumer side is a critical section guarded
// by a spin lock, so an SPU and thieves can share it. Pushing never waits for a consumer.
#pragma once

#include <atomic>

#include "job_record.h"
#include "spin_lock.h"

namespace cf::jobs::detail {

class JobQueue {
public:
    JobQueue() : m_tail(&m_stub), m_head(&m_stub) {}
    JobQueue(const JobQueue&) = delete;
    JobQueue& operator=(const JobQueue&) = delete;

    // Any thread. The exchange is sequentially consistent: together with the idle-worker counts
    // it forms the handshake that keeps a worker from sleeping past a submission (spu_pool.cpp).
    void push(QueueNode* n) { pushChain(n, n); }
    // Pushes first..last, already linked through `next`, with one exchange.
    void pushChain(QueueNode* first, QueueNode* last) {
        last->next.store(nullptr, std::memory_order_relaxed);
        QueueNode* prev = m_tail.exchange(last, std::memory_order_seq_cst);
        prev->next.store(first, std::memory_order_release);
    }

    // True unless the queue is empty. May be true while a push is half done or a pop of the last
    // element is in progress; never false while an element is queued. Both ends are read: when a
    // pop re-inserts the stub while a push is still linking, the tail is the stub although
    // elements remain, and only the head shows them.
    bool maybeNonEmpty() const {
        return m_tail.load(std::memory_order_seq_cst) != &m_stub || m_head.load(std::memory_order_seq_cst) != &m_stub;
    }

    // A cheap test for consumers polling: reads only the consumer end, which producers write once
    // per empty-to-non-empty transition, instead of the tail every push writes. May miss a push
    // that is still linking; use maybeNonEmpty() where that matters.
    bool hasLinked() const {
        const QueueNode* head = m_head.load(std::memory_order_acquire);
        return head != &m_stub || m_stub.next.load(std::memory_order_acquire) != nullptr;
    }

    // Pops the oldest element, or null when empty or when the oldest push is not linked yet.
    // Caller holds the consumer lock.
    JobRecord* popLocked() {
        QueueNode* head = m_head.load(std::memory_order_relaxed);
        QueueNode* next = head->next.load(std::memory_order_acquire);
        if (head == &m_stub) {
            if (next == nullptr) return nullptr;
            m_head.store(next, std::memory_order_relaxed);
            head = next;
            next = next->next.load(std::memory_order_acquire);
        }
        if (next != nullptr) {
            m_head.store(next, std::memory_order_relaxed);
            // The next pop reads that record's link: fetch it while this job runs.
            __builtin_prefetch(next);
            return asRecord(head);
        }
        if (m_tail.load(std::memory_order_acquire) != head) return nullptr;  // a push is linking
        push(&m_stub);
        next = head->next.load(std::memory_order_acquire);
        if (next != nullptr) {
            m_head.store(next, std::memory_order_relaxed);
            return asRecord(head);
        }
        return nullptr;  // another push slipped in before the stub; it links shortly
    }

    bool tryPop(JobRecord*& out) {
        if (!hasLinked() || !m_consumer.tryLock()) return false;
        out = popLocked();
        m_consumer.unlock();
        return out != nullptr;
    }
    JobRecord* pop() {
        if (!hasLinked()) return nullptr;
        SpinLockGuard guard(m_consumer);
        return popLocked();
    }
    // Pops up to `max` elements (oldest first) as a chain linked through `next`; returns how many.
    // `block` waits for the consumer lock, otherwise a busy queue yields nothing.
    uint32_t popBatch(uint32_t max, bool block, JobRecord*& first, JobRecord*& last) {
        if (!hasLinked()) return 0;
        if (block)
            m_consumer.lock();
        else if (!m_consumer.tryLock())
            return 0;
        uint32_t n = 0;
        first = last = nullptr;
        while (n < max) {
            JobRecord* r = popLocked();
            if (r == nullptr) break;
            if (last != nullptr) last->next.store(r, std::memory_order_relaxed);
            else first = r;
            last = r;
            ++n;
        }
        m_consumer.unlock();
        return n;
    }

private:
    alignas(64) std::atomic<QueueNode*> m_tail;  // producers
    alignas(64) SpinLock m_consumer;              // consumers
    std::atomic<QueueNode*> m_head;               // written under m_consumer; read by maybeNonEmpty()
    QueueNode m_stub;
};

}  // namespace cf::jobs::detail
