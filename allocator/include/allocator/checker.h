// The block-reuse checker: proves, without trusting the fences, that no block was handed out
// while the RSX could still read it (DESIGN.md "Fence-guarded blocks", checker mode).
//
// It is fed plain events and knows nothing of labels:
//   onClaim  from the allocator (ClaimListener): a writer took a block;
//   onFetch  from the RSX front end: it starts a fetch batch at an IO offset (before executing it).
// From them it keeps, per block, the interval during which the block may still be read:
//   owned    claimed, the RSX has not reached it yet (the writer's words are still to be read);
//   reading  the front end fetched a batch that starts inside it.
// The front end is one sequential reader; a block is only ever left by its last word (a JUMP to
// the next block or a RETURN to the main list — blocks never fall through, and poison follows the
// written words), and the RSX prefetches ahead of get but discards the words past a JUMP, so a
// batch is attributed to the block it starts in, and the first batch that starts elsewhere proves
// the stream is done with the block. Command words are copied into the front end's prefetch
// buffer and executed from there, so the back end does not read block memory afterwards.
// A claim of a block that is owned or being read is a violation.
//
// Threads: onClaim from any thread, onFetch from the RSX front end; a mutex orders them (checking
// mode only — the allocator's fast path does not pay for it).
#pragma once

#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include "allocator/allocator.h"

namespace cf::alloc {

struct Violation {
    enum class Reason : uint8_t { kOwned, kBeingRead };
    uint32_t block = 0;
    Reason reason = Reason::kOwned;
    ClaimInfo claimer;         // the claim that should not have happened
    ClaimInfo holder;          // the claim that still owns the block
    uint32_t claimIo = 0;      // IO offset of the block (the claimer's position in memory)
    uint32_t rsxIo = 0;        // where the RSX front end was: the start of its current batch
    uint64_t rsxBatch = 0;     // how many batches it had fetched by then
    std::string describe() const;
};

class ReuseChecker final : public ClaimListener {
public:
    ReuseChecker(uint32_t ioBase, uint32_t blockBytes, uint32_t blockCount);

    void onClaim(uint32_t block, const ClaimInfo& info) override;
    void onFetch(uint32_t ioOffset);

    uint64_t violationCount() const;
    uint64_t claims() const;
    uint64_t blocksRead() const;               // times the RSX entered a block
    std::vector<Violation> violations() const;  // the first kMaxKept
    static constexpr size_t kMaxKept = 64;

private:
    enum class State : uint8_t { kIdle, kOwned, kBeingRead };
    struct Block {
        State state = State::kIdle;
        ClaimInfo holder;
    };
    int64_t blockOf(uint32_t io) const;

    const uint32_t m_ioBase, m_blockBytes, m_count;
    mutable std::mutex m_mutex;
    std::vector<Block> m_blocks;
    int64_t m_current = -1;
    uint32_t m_rsxIo = 0;
    uint64_t m_batches = 0, m_claims = 0, m_blocksRead = 0, m_violationCount = 0;
    std::vector<Violation> m_kept;
};

}  // namespace cf::alloc
