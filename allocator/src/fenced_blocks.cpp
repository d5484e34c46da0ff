// Killzone 2's render-memory allocator (seed notes, "SPU memory allocation"; DESIGN.md
// "Fence-guarded blocks"): same-size blocks, each with its own fence label.
#include <algorithm>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "common/check.h"
#include "strategies.h"

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace cf::alloc::detail {

uint64_t nowNs() {
    return static_cast<uint64_t>(
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count());
}

void WaitBackoff::pause(bool urgent) {
    if (m_n < 64) {
#if defined(__x86_64__) || defined(__i386__)
        _mm_pause();
#endif
    } else {
        // A longer wait (memory is short): sleep rather than spin or yield, so six waiting SPU
        // threads do not take the cores from the RSX that is about to free their memory (and a
        // yield on a loaded host gives the core away for a whole time slice; a sleep wakes on time).
        if (urgent) m_sleepUs = 20;
        std::this_thread::sleep_for(std::chrono::microseconds(m_sleepUs));
        if (!urgent && m_sleepUs < kMaxSleepUs) m_sleepUs *= 2;
    }
    ++m_n;
}

namespace {

class FencedBlocks final : public CommandAllocator {
public:
    FencedBlocks(const AllocatorConfig& c, FenceLabels& labels)
        : CommandAllocator(c, labels, size_t{c.blockBytes} * c.blockCount),
          m_blockWords(c.blockBytes / 4),
          m_everClaimed(c.blockCount) {
        CHECK_GE(c.blockBytes, 64u);
        CHECK_EQ(c.blockBytes % 16, 0u);
        CHECK_GE(c.blockCount, 2u);  // the guarantee of progress needs two (docs/ALLOCATOR.md "Progress")
        CHECK_GE(c.firstLabel, kFirstUserLabel);
        CHECK_LE(c.firstLabel + c.blockCount, kLabelCount);
    }

    StrategyKind kind() const override { return StrategyKind::kFencedBlocks; }

    void initLabels() override {
        for (uint32_t i = 0; i < m_config.blockCount; ++i) m_labels.store(label(i), kFenceFree);
    }

    Status beginFrame(uint64_t /*frame*/) override { return {}; }

    Result<Chunk> acquire(const WriterId& writer, const Chunk* previous, uint32_t minWords) override {
        CHECK_LE(minWords, m_blockWords);
        // Only an injection needs a ticket before the claim: a shared counter less on the hot path.
        const bool injected = m_config.inject != Injection::kNone &&
                              m_tickets.fetch_add(1, std::memory_order_relaxed) % std::max(1u, m_config.injectEvery) == 0;
        // The claim's own cost, with the tick counter (no clock read on the claim path: ClaimTimer).
        const uint64_t t0 = m_claimSamples ? ClaimTimer::ticks() : 0;
        uint64_t stallStart = 0;
        WaitBackoff backoff;
        int32_t block = -1;
        while ((block = tryClaim(writer, injected)) < 0) {
            if (m_config.failWhenFull) {
                m_failures.fetch_add(1, std::memory_order_relaxed);
                return Error{"no free block", where(writer), "all " + std::to_string(m_config.blockCount) +
                                                                 " blocks are in use and the allocator fails when full",
                             ExitCode::kCheckFailed};
            }
            const uint64_t now = nowNs();
            if (stallStart == 0) stallStart = now;
            if (aborted()) {
                recordStall(now - stallStart);
                m_failures.fetch_add(1, std::memory_order_relaxed);
                return Error{"no free block", where(writer), "the run was stopped", ExitCode::kCheckFailed};
            }
            if (now - stallStart > static_cast<uint64_t>(m_config.watchdog.count()) * 1'000'000) {
                recordStall(now - stallStart);
                m_failures.fetch_add(1, std::memory_order_relaxed);
                return Error{"no free block", where(writer),
                             "waited " + std::to_string(m_config.watchdog.count()) + " ms (watchdog) for one of " +
                                 std::to_string(m_config.blockCount) + " blocks",
                             ExitCode::kCheckFailed};
            }
            backoff.pause(isHead(writer));
        }
        if (stallStart) recordStall(nowNs() - stallStart);
        else if (m_claimSamples) recordClaimTicks(ClaimTimer::ticks() - t0);

        const uint64_t claimNumber = m_claims.fetch_add(1, std::memory_order_relaxed);
        // A load first: after warm-up every block has been claimed, and a plain read keeps the
        // flags' cache line shared instead of bouncing it between SPUs.
        std::atomic<bool>& ever = m_everClaimed[static_cast<size_t>(block)];
        if (ever.load(std::memory_order_relaxed) || ever.exchange(true, std::memory_order_relaxed))
            m_reuses.fetch_add(1, std::memory_order_relaxed);
        // The window only grows when a claim found every block below it busy (tryClaim), so the
        // highest block ever claimed is the memory the pool must provide.
        notePeak(size_t{static_cast<uint32_t>(block) + 1} * m_config.blockBytes);

        Chunk c;
        c.block = block;
        c.words = m_blockWords;
        c.host = static_cast<uint32_t*>(regionHost()) + size_t{static_cast<uint32_t>(block)} * m_blockWords;
        c.io = m_config.ioBase + static_cast<uint32_t>(block) * m_config.blockBytes;
        c.chain = previous ? previous->chain + 1 : 0;
        c.earlyFree = injected && m_config.inject == Injection::kEarlyFree;
        if (m_config.poison) {
            // A block handed out again must never be executed as what it held: whatever the RSX
            // might still fetch from it now is invalid words (the second line of defence).
            for (uint32_t i = 0; i < m_blockWords; ++i)
                std::atomic_ref<uint32_t>(c.host[i]).store(kPoisonWord, std::memory_order_relaxed);
        }
        if (m_config.listener)
            m_config.listener->onClaim(ClaimInfo{writer, c.chain, claimNumber, block, c.io, m_config.blockBytes});
        return c;
    }

    void finishList(const WriterId&, const Chunk&, uint32_t) override {}

    void writeChainPrologue(cmdbuf::CommandWriter& w, const Chunk* previous, const Chunk& next) override {
        // B's first command frees A: the back end writes it only once everything before it —
        // all of A — has been consumed and rendered.
        if (previous) writeBackEndLabel(w, label(static_cast<uint32_t>(previous->block)), kFenceFree);
        // The injected bug: the block frees itself one fence early, while the RSX is still in it.
        if (next.earlyFree) writeBackEndLabel(w, label(static_cast<uint32_t>(next.block)), kFenceFree);
    }

    void writeListEpilogue(cmdbuf::CommandWriter& w, const Chunk& last) override {
        const size_t start = w.size();
        writeBackEndLabel(w, label(static_cast<uint32_t>(last.block)), kFenceFree);
        padToSyncWords(w, start);
    }

    void writeFrameEnd(cmdbuf::CommandWriter& w, uint64_t) override {
        const size_t start = w.size();
        padToSyncWords(w, start);
    }

    size_t bytesInUse() const override {
        size_t n = 0;
        for (uint32_t i = 0; i < m_config.blockCount; ++i) n += m_labels.load(label(i)) != kFenceFree;
        return n * m_config.blockBytes;
    }

private:
    uint32_t label(uint32_t block) const { return m_config.firstLabel + block; }

    static std::string where(const WriterId& w) {
        return "frame " + std::to_string(w.frame) + " slot " + std::to_string(w.slot);
    }

    // The walk over the blocks (seed notes): a block whose fence says free is taken by a CAS from
    // free to busy, so two SPUs never get the same block. No lock. Blocks below kHeadReserve are
    // the head's reserve: only the sub-list the RSX will wait on next may take them
    // (docs/ALLOCATOR.md "Progress").
    //
    // Where the walk starts (docs/ALLOCATOR.md "Where a claim looks"): blocks [reserve, window)
    // have been claimed before. Each SPU walks them from where its last claim ended — the blocks
    // after it are the ones it and the others claimed longest ago, so the first it looks at is
    // nearly always free again, instead of walking past every busy low block as first fit does.
    // Only when the whole window is busy does the walk go on above it, first fit, and widen the
    // window: so, as with first fit, the highest block ever claimed is a block the workload
    // needed (every block below it was busy when the walk looked).
    int32_t tryClaim(const WriterId& writer, bool injected) {
        const uint32_t n = m_config.blockCount;
        if (injected && m_config.inject == Injection::kReuseUnfenced) {
            const uint32_t b = static_cast<uint32_t>(m_roundRobin.fetch_add(1, std::memory_order_relaxed) % n);
            m_labels.store(label(b), kFenceBusy);
            return static_cast<int32_t>(b);
        }
        const uint32_t lo = std::min(kHeadReserve, n);
        const uint32_t window = std::max(lo, m_window.load(std::memory_order_relaxed));
        std::atomic<uint32_t>* hint = writer.spu >= 0 ? &m_hints[static_cast<size_t>(writer.spu) % kHints].next : nullptr;
        uint32_t start = hint ? hint->load(std::memory_order_relaxed) : lo;
        if (start < lo || start >= window) start = lo;
        int32_t got = -1;
        // The window, from the hint round to it.
        for (uint32_t i = start; got < 0 && i < window; ++i) got = tryBlock(i, injected);
        for (uint32_t i = lo; got < 0 && i < start; ++i) got = tryBlock(i, injected);
        // Above the window, first fit; a claim here widens the window.
        for (uint32_t i = window; got < 0 && i < n; ++i) {
            if ((got = tryBlock(i, injected)) >= 0) {
                uint32_t w = m_window.load(std::memory_order_relaxed);
                while (i + 1 > w && !m_window.compare_exchange_weak(w, i + 1, std::memory_order_relaxed)) {
                }
            }
        }
        // The reserve, for the head only, once nothing else is free: kept for when the pool runs
        // short, and not looked at on every claim of the head (its labels are the ones the RSX
        // writes most often when heads use them).
        if (got < 0 && isHead(writer))
            for (uint32_t i = 0; got < 0 && i < lo; ++i) got = tryBlock(i, injected);
        if (got >= static_cast<int32_t>(lo) && hint) hint->store(static_cast<uint32_t>(got) + 1, std::memory_order_relaxed);
        return got;
    }

    // One look at block i's fence; the CAS takes it if it reads free.
    int32_t tryBlock(uint32_t i, bool injected) {
        if (m_labels.load(label(i)) != kFenceFree) return -1;
        if (injected && m_config.inject == Injection::kSkipFence) return static_cast<int32_t>(i);
        uint32_t expected = kFenceFree;
        return m_labels.compareExchange(label(i), expected, kFenceBusy) ? static_cast<int32_t>(i) : -1;
    }

    const uint32_t m_blockWords;
    std::vector<std::atomic<bool>> m_everClaimed;
    alignas(64) std::atomic<uint64_t> m_tickets{0};
    alignas(64) std::atomic<uint64_t> m_roundRobin{0};
    // One past the highest block ever claimed; read by every claim, written only when it grows.
    alignas(64) std::atomic<uint32_t> m_window{0};
    // Per SPU: the block after its last claim. Each on its own cache line, written only by the
    // SPU's own claims (a job runs on one SPU thread at a time).
    struct alignas(64) Hint {
        std::atomic<uint32_t> next{0};
    };
    static constexpr size_t kHints = 8;
    Hint m_hints[kHints];
};

}  // namespace

std::unique_ptr<CommandAllocator> makeFencedBlocks(const AllocatorConfig& config, FenceLabels& labels) {
    return std::make_unique<FencedBlocks>(config, labels);
}

}  // namespace cf::alloc::detail
