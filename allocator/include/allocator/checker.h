// The reuse checker: proves, without trusting the fences, that no command memory was handed out
// while the RSX could still read it (DESIGN.md "Fence-guarded blocks", checker mode;
// docs/ALLOCATOR.md "The checker").
//
// It is fed plain events and knows nothing of labels:
//   onClaim / onTrim  from the allocator (ClaimListener): a writer took [io, io + bytes);
//   onFetch           from the RSX front end: it starts a fetch batch at an IO offset, having
//                     queued `opsIssued` back-end operations before it;
//   onRetire          from the RSX back end: its first `opsRetired` operations are finished;
//   onRead            from the RSX back end: a draw reads [io, io + bytes) (its fragment
//                     program's descriptor and constants, vertex or index data).
// From them it keeps, per claim, the interval during which the RSX may still read it:
//   owned     claimed, the front end has not reached it (the writer's words are still to be read);
//   reading   the front end fetched a batch that starts inside it;
//   draining  the front end has left it, but the back end has not finished the operations the
//             front end queued while it was there — a draw queued from this memory reads its
//             descriptor and constants only when the back end executes it;
//   then the claim is over and the memory is free.
// The front end is one sequential reader that leaves a chunk only by its last word (a JUMP or a
// RETURN) and discards what it prefetched past it, so a batch is attributed to the claim it starts
// in. A claim that overlaps a live claim is a violation; so is a back-end read of memory that no
// live claim covers or that another writer owns by then (the data outlived its memory: exactly
// what happens when embedded data is freed before the draw that reads it).
//
// Threads: onClaim from any SPU thread, onFetch from the front end, onRetire and onRead from the
// back end; one mutex orders them (checking mode only — the allocator's fast path does not pay).
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "allocator/allocator.h"

namespace cf::alloc {

struct Violation {
    enum class Reason : uint8_t {
        kOwned,           // claimed while another writer still owned it (the RSX had not read it yet)
        kBeingRead,       // claimed while the RSX front end was reading it
        kDraining,        // claimed while the RSX back end still had work from it to do
        kReadAfterFree,   // the back end read memory no live claim covered
        kReadReclaimed,   // the back end read memory another writer had claimed since
    };
    Reason reason = Reason::kOwned;
    int32_t block = -1;        // fenced blocks: the block index
    ClaimInfo claimer;         // the claim that should not have happened (or the owner at a bad read)
    ClaimInfo holder;          // the claim that still held the memory (for a read: the one read)
    uint32_t claimIo = 0;      // the claimer's position in memory
    uint32_t readIo = 0, readBytes = 0;  // a bad read
    uint32_t rsxIo = 0;        // where the RSX front end was: the start of its current batch
    uint64_t rsxBatch = 0;     // how many batches it had fetched by then
    uint64_t rsxOpsRetired = 0;  // how far the back end was
    std::string describe() const;
};

class ReuseChecker final : public ClaimListener {
public:
    // The memory the allocator hands out: [ioBase, ioBase + regionBytes).
    ReuseChecker(uint32_t ioBase, uint64_t regionBytes);

    void onClaim(const ClaimInfo& info) override;
    void onTrim(uint32_t io, uint32_t bytes) override;
    void onFetch(uint32_t ioOffset, uint64_t opsIssued);
    void onRetire(uint64_t opsRetired);
    void onRead(uint32_t io, uint32_t bytes);

    uint64_t violationCount() const;
    uint64_t claims() const;
    uint64_t blocksRead() const;               // times the RSX entered a claimed chunk
    uint64_t readsChecked() const;             // back-end reads of allocator memory
    std::vector<Violation> violations() const;  // the first kMaxKept
    static constexpr size_t kMaxKept = 64;

private:
    enum class State : uint8_t { kOwned, kReading, kDraining };
    struct Claim {
        uint32_t end = 0;
        State state = State::kOwned;
        uint64_t drainUntil = 0;  // kDraining: over once the back end retired this many ops
        ClaimInfo info;
    };
    using Map = std::map<uint32_t, Claim>;  // by start IO; live claims never overlap
    bool inRegion(uint32_t io) const { return io >= m_ioBase && uint64_t{io} - m_ioBase < m_regionBytes; }
    Map::iterator containing(uint32_t io);
    void record(Violation v);
    void retireDrained();

    const uint32_t m_ioBase;
    const uint64_t m_regionBytes;
    mutable std::mutex m_mutex;
    Map m_live;
    std::map<uint32_t, ClaimInfo> m_lastFreed;  // by start IO: who last held memory now free
    std::deque<std::pair<uint32_t, uint64_t>> m_draining;  // (start IO, drainUntil), in drainUntil order
    uint32_t m_current = ~0u;         // start IO of the claim the front end is in (~0u: none)
    bool m_inClaim = false;
    uint32_t m_rsxIo = 0;
    uint64_t m_batches = 0, m_retired = 0;
    uint64_t m_claims = 0, m_blocksRead = 0, m_reads = 0, m_violationCount = 0;
    std::vector<Violation> m_kept;
};

}  // namespace cf::alloc
