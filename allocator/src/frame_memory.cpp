// The two strategies Killzone 2's allocator is measured against (seed notes, "SPU memory
// allocation"): a ring guarded by a frame fence, and double-buffered frame memory.
#include <deque>
#include <mutex>
#include <string>

#include "common/check.h"
#include "strategies.h"

namespace cf::alloc::detail {

namespace {

std::string frameSlot(const WriterId& w) {
    return "frame " + std::to_string(w.frame) + " slot " + std::to_string(w.slot);
}

// Frame fences hold frame + 1, so the initial 0 means "no frame done yet".
uint32_t frameFenceValue(uint64_t frame) { return static_cast<uint32_t>(frame + 1); }
bool framePassed(uint32_t label, uint64_t frame) {
    return static_cast<int32_t>(label - frameFenceValue(frame)) >= 0;  // wrap-safe
}

class CommonFrameFence : public CommandAllocator {
protected:
    using CommandAllocator::CommandAllocator;
    void initLabels() override { m_labels.store(m_config.frameLabel, 0); }
    void writeListEpilogue(cmdbuf::CommandWriter& w, const Chunk&) override { padToSyncWords(w, w.size()); }
    void writeChainPrologue(cmdbuf::CommandWriter&, const Chunk*, const Chunk&) override {}
    void writeFrameEnd(cmdbuf::CommandWriter& w, uint64_t frame) override {
        // The frame fence: a back-end label, so it lands after every draw of the frame.
        const size_t start = w.size();
        writeBackEndLabel(w, m_config.frameLabel, frameFenceValue(frame));
        padToSyncWords(w, start);
    }
    bool waitFrame(uint64_t frame, uint64_t& waitedNs) {
        const uint64_t t0 = nowNs();
        WaitBackoff backoff;
        while (!framePassed(m_labels.load(m_config.frameLabel), frame)) {
            if (nowNs() - t0 > static_cast<uint64_t>(m_config.watchdog.count()) * 1'000'000) {
                waitedNs = nowNs() - t0;
                return false;
            }
            backoff.pause();
        }
        waitedNs = nowNs() - t0;
        return true;
    }
};

// Ring: one head, written in slot order. A writer may start only when the list before it in the
// stream is finished (its turn), so out-of-order SPU jobs are serialised on the turn: that wait is
// the cost the ring imposes on them (counted as stall time).
class Ring final : public CommonFrameFence {
public:
    Ring(const AllocatorConfig& c, FenceLabels& labels)
        : CommonFrameFence(c, labels, c.regionBytes ? c.regionBytes : size_t{c.blockBytes} * c.blockCount),
          m_words(static_cast<uint32_t>((c.regionBytes ? c.regionBytes : size_t{c.blockBytes} * c.blockCount) / 4)) {
        CHECK_GE(m_words, c.blockBytes / 4);
    }
    StrategyKind kind() const override { return StrategyKind::kRing; }
    Status beginFrame(uint64_t) override { return {}; }

    Result<Chunk> acquire(const WriterId& writer, const Chunk* previous, uint32_t minWords) override {
        const uint64_t t0 = m_claimSamples ? ClaimTimer::ticks() : 0;
        uint64_t stallStart = 0;
        WaitBackoff backoff;
        auto timedOut = [&](uint64_t now) {
            return aborted() || now - stallStart > static_cast<uint64_t>(m_config.watchdog.count()) * 1'000'000;
        };
        if (!previous) {
            while (m_turn.load(std::memory_order_acquire) != writer.sequence) {
                const uint64_t now = nowNs();
                if (!stallStart) stallStart = now;
                if (timedOut(now)) return fail(writer, "waited for its turn in slot order past the watchdog", now - stallStart);
                backoff.pause();
            }
        }
        // Only the writer whose turn it is touches the head.
        const uint32_t blockWords = m_config.blockBytes / 4;
        while (true) {
            reclaim();
            const uint32_t pos = static_cast<uint32_t>(m_head % m_words);
            const uint32_t contiguous = m_words - pos;
            const uint32_t skip = contiguous < minWords + 1 ? contiguous : 0;  // wrap: JUMP to the start
            const uint32_t want = skip ? std::min(blockWords, m_words) : std::min(blockWords, contiguous);
            if (m_head + skip + want - m_tail.load(std::memory_order_relaxed) <= m_words) {
                m_head += skip;
                const uint32_t at = static_cast<uint32_t>(m_head % m_words);
                m_head += want;
                notePeak(static_cast<size_t>(m_head - m_tail.load(std::memory_order_relaxed)) * 4);
                if (stallStart) recordStall(nowNs() - stallStart);
                else if (m_claimSamples) recordClaimTicks(ClaimTimer::ticks() - t0);
                m_claims.fetch_add(1, std::memory_order_relaxed);
                if (m_head > m_words) m_reuses.fetch_add(1, std::memory_order_relaxed);
                Chunk c;
                c.host = static_cast<uint32_t*>(regionHost()) + at;
                c.io = m_config.ioBase + at * 4;
                c.words = want;
                c.chain = previous ? previous->chain + 1 : 0;
                if (m_config.poison)
                    for (uint32_t i = 0; i < c.words; ++i) std::atomic_ref<uint32_t>(c.host[i]).store(kPoisonWord, std::memory_order_relaxed);
                if (m_config.listener) m_config.listener->onClaim(ClaimInfo{writer, c.chain, m_claimNumber++, -1, c.io, want * 4});
                return c;
            }
            if (m_config.failWhenFull) return fail(writer, "the ring is full", 0);
            const uint64_t now = nowNs();
            if (!stallStart) stallStart = now;
            if (timedOut(now)) return fail(writer, "the ring stayed full past the watchdog", now - stallStart);
            backoff.pause();
        }
    }

    void finishList(const WriterId& writer, const Chunk& last, uint32_t usedWords) override {
        // Give back the unused end of the last chunk: the next writer continues right after.
        const uint64_t chunkStart = m_head - last.words;
        m_head = chunkStart + usedWords;
        if (m_config.listener) m_config.listener->onTrim(last.io, usedWords * 4);
        if (writer.lastInFrame) {
            std::lock_guard lk(m_frameMutex);
            m_frameEnds.push_back({writer.frame, m_head});
        }
        m_turn.store(writer.sequence + 1, std::memory_order_release);
    }

    size_t bytesInUse() const override {
        return static_cast<size_t>(m_headPublished.load(std::memory_order_relaxed) - m_tail.load(std::memory_order_relaxed)) * 4;
    }

private:
    Result<Chunk> fail(const WriterId& writer, const std::string& why, uint64_t stalled) {
        if (stalled) recordStall(stalled);
        m_failures.fetch_add(1, std::memory_order_relaxed);
        return Error{"no ring space", frameSlot(writer), why, ExitCode::kCheckFailed};
    }

    // Frames whose fence passed give their memory back (the tail moves past them).
    void reclaim() {
        m_headPublished.store(m_head, std::memory_order_relaxed);
        std::lock_guard lk(m_frameMutex);
        const uint32_t fence = m_labels.load(m_config.frameLabel);
        while (!m_frameEnds.empty() && framePassed(fence, m_frameEnds.front().frame)) {
            m_tail.store(m_frameEnds.front().end, std::memory_order_relaxed);
            m_frameEnds.pop_front();
        }
    }

    struct FrameEnd {
        uint64_t frame;
        uint64_t end;
    };
    const uint32_t m_words;
    alignas(64) std::atomic<uint64_t> m_turn{0};
    uint64_t m_head = 0;  // word position over the run (only the turn holder touches it)
    uint64_t m_claimNumber = 0;  // only the turn holder touches it
    std::atomic<uint64_t> m_headPublished{0};
    std::atomic<uint64_t> m_tail{0};
    std::mutex m_frameMutex;
    std::deque<FrameEnd> m_frameEnds;
};

// Double buffer: frame f writes half f % 2 by bumping a pointer (no order between writers); the
// half is reused by frame f + 2 once frame f's fence passed, so the PPU waits for it.
class DoubleBuffer final : public CommonFrameFence {
public:
    DoubleBuffer(const AllocatorConfig& c, FenceLabels& labels)
        : CommonFrameFence(c, labels, c.regionBytes ? c.regionBytes : size_t{c.blockBytes} * c.blockCount),
          m_halfWords(static_cast<uint32_t>((c.regionBytes ? c.regionBytes : size_t{c.blockBytes} * c.blockCount) / 8)) {
        CHECK_GE(m_halfWords, c.blockBytes / 4);
    }
    StrategyKind kind() const override { return StrategyKind::kDoubleBuffer; }

    Status beginFrame(uint64_t frame) override {
        if (frame >= 2) {
            uint64_t waited = 0;
            const bool ok = waitFrame(frame - 2, waited);
            m_frameWaitNs.fetch_add(waited, std::memory_order_relaxed);
            if (!ok)
                return Error{"double buffer", "frame " + std::to_string(frame),
                             "frame " + std::to_string(frame - 2) + "'s fence did not pass within the watchdog",
                             ExitCode::kCheckFailed};
            if (frame >= 4) m_reuses.fetch_add(1, std::memory_order_relaxed);
        }
        m_used[frame % 2].store(0, std::memory_order_relaxed);
        return {};
    }

    Result<Chunk> acquire(const WriterId& writer, const Chunk* previous, uint32_t minWords) override {
        const uint64_t t0 = m_claimSamples ? ClaimTimer::ticks() : 0;
        const uint32_t half = static_cast<uint32_t>(writer.frame % 2);
        const uint32_t want = std::max(minWords, m_config.blockBytes / 4);
        const uint32_t at = m_used[half].fetch_add(want, std::memory_order_relaxed);
        if (at + want > m_halfWords) {
            m_failures.fetch_add(1, std::memory_order_relaxed);
            return Error{"double buffer", frameSlot(writer),
                         "the frame needs more than its half (" + std::to_string(m_halfWords * 4) + " bytes)",
                         ExitCode::kCheckFailed};
        }
        // Each half must hold the largest frame: the memory double buffering needs is twice that.
        notePeak(size_t{at + want} * 4 * 2);
        if (m_claimSamples) recordClaimTicks(ClaimTimer::ticks() - t0);
        const uint64_t claimNumber = m_claims.fetch_add(1, std::memory_order_relaxed);
        Chunk c;
        const uint32_t word = half * m_halfWords + at;
        c.host = static_cast<uint32_t*>(regionHost()) + word;
        c.io = m_config.ioBase + word * 4;
        c.words = want;
        c.chain = previous ? previous->chain + 1 : 0;
        if (m_config.poison)
            for (uint32_t i = 0; i < c.words; ++i) std::atomic_ref<uint32_t>(c.host[i]).store(kPoisonWord, std::memory_order_relaxed);
        if (m_config.listener) m_config.listener->onClaim(ClaimInfo{writer, c.chain, claimNumber, -1, c.io, want * 4});
        return c;
    }

    void finishList(const WriterId&, const Chunk&, uint32_t) override {}

    size_t bytesInUse() const override {
        return (size_t{m_used[0].load(std::memory_order_relaxed)} + m_used[1].load(std::memory_order_relaxed)) * 4;
    }

private:
    const uint32_t m_halfWords;
    std::atomic<uint32_t> m_used[2]{};
};

}  // namespace

std::unique_ptr<CommandAllocator> makeRing(const AllocatorConfig& config, FenceLabels& labels) {
    return std::make_unique<Ring>(config, labels);
}
std::unique_ptr<CommandAllocator> makeDoubleBuffer(const AllocatorConfig& config, FenceLabels& labels) {
    return std::make_unique<DoubleBuffer>(config, labels);
}

}  // namespace cf::alloc::detail
