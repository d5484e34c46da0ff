// Command-memory strategies behind one interface, and the writer SPU jobs use to fill sub-lists.
//
// Three strategies (docs/ALLOCATOR.md compares them):
//   fenced blocks  Killzone 2's allocator (seed notes, "SPU memory allocation"): a fixed number of
//                  same-size blocks, each with its own fence label. A claim walks the blocks and
//                  takes one whose fence says free with a compare-and-swap; a writer that fills
//                  block A takes B, ends A with a JUMP to B and writes as B's first command a
//                  back-end label write that frees A; the last block is freed by a fence the main
//                  list executes after the CALL of the sub-list returns.
//   ring           memory written in order from a head, freed by a per-frame fence; out-of-order
//                  writers take turns in slot order (the cost the ring imposes on them).
//   double buffer  frame N+1 is written into one half while the RSX consumes frame N from the
//                  other; a half is reused once the fence of the frame that used it passed.
//
// Memory is one host region the allocator owns; the glue maps it into RSX IO space at ioBase()
// (a multiple of 1 MiB, cellGcmMapMainMemory's granularity). Writers never store plain words into
// it: SubListWriter stages a chunk (the SPU's local store) and publishes it with relaxed atomic
// stores (the DMA put), because the RSX prefetches ahead with atomic loads and may read words of a
// neighbouring chunk it will then discard.
//
// Threads: acquire()/finishList() from any SPU thread; beginFrame() and the statistics from the
// PPU thread. Construction and the region accessors before the RSX runs.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <set>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "allocator/fence.h"
#include "cmdbuf/writer.h"
#include "common/error.h"

namespace cf::alloc {

enum class StrategyKind : uint8_t { kFencedBlocks, kRing, kDoubleBuffer };
std::string_view strategyName(StrategyKind k);  // "blocks", "ring", "double"
std::optional<StrategyKind> parseStrategy(std::string_view name);

// Deliberate bugs for the stress test; each must be caught by the checker (docs/ALLOCATOR.md).
enum class Injection : uint8_t {
    kNone,
    kEarlyFree,      // a block's freeing fence is written one fence early: as its own first command
    kSkipFence,      // the claim omits its fence write (the reset to busy), so the block still reads free
    kReuseUnfenced,  // the claim takes the next block in turn without looking at its fence
};
std::string_view injectionName(Injection i);  // "none", "early-free", "skip-fence", "reuse-unfenced"
std::optional<Injection> parseInjection(std::string_view name);

// Who claims: the display-list job, in stream terms (the claimer of a violation report).
struct WriterId {
    uint64_t frame = 0;
    uint32_t slot = 0;       // slot index in the frame's main list
    uint64_t sequence = 0;   // sub-list number over the whole run, dense from 0 in slot order
    bool lastInFrame = false;
    int spu = -1;
    std::string_view job;    // the job's name (must outlive the run's reports)
};

struct ClaimInfo {
    WriterId writer;
    uint32_t chain = 0;      // 0 = the sub-list's first block, 1 = the next, …
    uint64_t claimNumber = 0;
    int32_t block = -1;      // fenced blocks: the block index (ring, double buffer: -1)
    uint32_t io = 0;         // the memory handed out: [io, io + bytes) of IO space
    uint32_t bytes = 0;
};

// Sees every claim (the checker). Called on the claiming thread right after the claim.
class ClaimListener {
public:
    virtual ~ClaimListener() = default;
    virtual void onClaim(const ClaimInfo& info) = 0;
    // The claim at `io` now holds only its first `bytes` (the ring gives back a list's unused end).
    virtual void onTrim(uint32_t /*io*/, uint32_t /*bytes*/) {}
};

struct AllocatorConfig {
    StrategyKind kind = StrategyKind::kFencedBlocks;
    uint32_t blockBytes = 4096;     // fenced: block size; ring/double: size of a writer's chunk
    uint32_t blockCount = 32;       // fenced only
    uint32_t firstLabel = 72;       // fenced: block i uses label firstLabel + i
    uint32_t frameLabel = 70;       // ring and double buffer: the frame fence
    size_t regionBytes = 0;         // ring / double buffer memory (0 = blockBytes * blockCount)
    uint32_t ioBase = 0;            // where the glue maps the region (1 MiB aligned)
    bool failWhenFull = false;      // false: a claimer waits (stall time); true: it fails at once
    std::chrono::milliseconds watchdog{2000};  // the longest wait before a claim fails
    bool poison = false;            // fill a block with invalid words when it is claimed
    bool measureClaims = false;     // record the cost of every claim (median, p99) with ClaimTimer
    Injection inject = Injection::kNone;
    uint32_t injectEvery = 4;       // apply the injection to one claim in this many
    ClaimListener* listener = nullptr;
};

// The word poisoned memory holds: neither a method header nor a flow word, so the RSX faults
// (kInvalidCommand) if it ever executes memory that was handed out again.
inline constexpr uint32_t kPoisonWord = 0xDEADBEEFu;
static_assert(cmdbuf::classifyWord(kPoisonWord) == cmdbuf::WordType::kInvalid);

// A piece of command memory handed to one writer.
struct Chunk {
    uint32_t* host = nullptr;
    uint32_t io = 0;
    uint32_t words = 0;
    int32_t block = -1;  // fenced blocks: the block index
    uint32_t chain = 0;
    bool earlyFree = false;  // Injection::kEarlyFree chose this claim
};

struct AllocatorStats {
    uint64_t claims = 0;
    uint64_t reuses = 0;          // claims of a block that had been claimed before
    uint64_t failures = 0;        // claims that failed (full and failWhenFull, or the watchdog)
    uint64_t stallNs = 0;         // claimers waiting for memory, all threads
    uint64_t maxStallNs = 0;      // the longest single wait
    uint64_t frameWaitNs = 0;     // beginFrame() waiting for a frame fence (PPU)
    size_t peakBytes = 0;         // the most memory the strategy needed at once
    // With measureClaims: one sample per uncontended claim, ns, the timer's own cost taken off
    // (ClaimTimer).
    std::vector<uint32_t> claimNs;
};

// The claim timer (measureClaims). A claim costs tens of nanoseconds, as much as one
// steady_clock read on a virtual machine (~20 ns), so it is not timed with the clock: on x86 it
// reads the time-stamp counter (LFENCE; RDTSC — the fence keeps the read after the claim's last
// instruction) before and after the claim, and converts with a ratio measured once per process:
// counter ticks over steady_clock nanoseconds across 20 ms. The counter must tick at a constant
// rate (the CPU's constant_tsc, nonstop_tsc flags; every x86-64 server of the last decade).
// A sample is (ticks − overheadTicks()) / ticksPerNs(), where overheadTicks() is the median of
// two reads back to back: what the timer adds to every sample. Elsewhere the counter is
// steady_clock's nanoseconds (ticksPerNs() = 1), with the same overhead taken off.
struct ClaimTimer {
    static uint64_t ticks();
    static double ticksPerNs();
    static double overheadTicks();
    // Raw tick difference → ns, the overhead taken off (0 at least).
    static uint32_t toNs(uint64_t ticks);
};

class CommandAllocator {
public:
    virtual ~CommandAllocator() = default;
    static std::unique_ptr<CommandAllocator> create(const AllocatorConfig& config, FenceLabels& labels);

    virtual StrategyKind kind() const = 0;
    const AllocatorConfig& config() const { return m_config; }
    uint32_t ioBase() const { return m_config.ioBase; }
    size_t regionBytes() const { return m_regionBytes; }  // a multiple of 1 MiB
    void* regionHost() { return m_region.get(); }

    // Sets every fence the strategy uses to its initial value. Before the RSX runs.
    virtual void initLabels() = 0;
    // PPU, before frame `frame`'s jobs are submitted (double buffer: waits for frame − 2's fence).
    virtual Status beginFrame(uint64_t frame) = 0;

    // The guarantee of progress (docs/ALLOCATOR.md "Progress"). The head is the oldest sub-list
    // not finished — the one the RSX will wait on. Fenced blocks keep a reserve only the head may
    // claim. The driver calls listFinished(sequence) for every sub-list, in any order, once its
    // last chunk is linked into the stream (or once it was dropped): from then on the RSX frees
    // everything the list holds without help from any SPU. Any thread.
    void listFinished(uint64_t sequence);
    uint64_t head() const { return m_head.load(std::memory_order_acquire); }
    bool isHead(const WriterId& w) const { return w.sequence == head(); }
    // Fenced blocks: how many blocks only the head may claim.
    static constexpr uint32_t kHeadReserve = 2;

    // Makes every claim that waits, now or later, fail at once (the run is being stopped: the RSX
    // faulted or the checker found a violation). Any thread.
    void abort() { m_aborted.store(true, std::memory_order_relaxed); }
    bool aborted() const { return m_aborted.load(std::memory_order_relaxed); }
    // A chunk for `writer`; `previous` is the chunk it fills now (nullptr for the first).
    // minWords: the chunk must hold at least this many words.
    virtual Result<Chunk> acquire(const WriterId& writer, const Chunk* previous, uint32_t minWords) = 0;
    // The writer is done; `last` is its last chunk, `usedWords` of which it wrote.
    virtual void finishList(const WriterId& writer, const Chunk& last, uint32_t usedWords) = 0;

    // Commands a strategy adds to the stream (each at most kSyncWords words, NOPs when none):
    //   chain prologue  first words of a chunk (fenced: frees `previous`, null for the first)
    //   list epilogue   in the main list after the CALL returns (fenced: frees the last block)
    //   frame end       at the end of the frame's main list (ring, double: the frame fence)
    static constexpr uint32_t kSyncWords = 4;
    virtual void writeChainPrologue(cmdbuf::CommandWriter& w, const Chunk* previous, const Chunk& next) = 0;
    virtual void writeListEpilogue(cmdbuf::CommandWriter& w, const Chunk& last) = 0;
    virtual void writeFrameEnd(cmdbuf::CommandWriter& w, uint64_t frame) = 0;

    // Bytes held now (claimed and not yet seen free) — approximate while writers run.
    virtual size_t bytesInUse() const = 0;
    AllocatorStats stats() const;

    // Copies staged words into memory the RSX may be prefetching (relaxed atomic stores, the DMA
    // put); a later release store (slot patch, put) publishes them.
    static void publish(uint32_t* dst, std::span<const uint32_t> words);

protected:
    CommandAllocator(const AllocatorConfig& config, FenceLabels& labels, size_t regionBytes);
    void recordStall(uint64_t ns);
    void recordClaimTicks(uint64_t ticks);  // ClaimTimer::ticks() after − before
    void notePeak(size_t bytes);
    static void writeBackEndLabel(cmdbuf::CommandWriter& w, uint32_t label, uint32_t value);
    static void padToSyncWords(cmdbuf::CommandWriter& w, size_t startSize);

    AllocatorConfig m_config;
    FenceLabels& m_labels;
    size_t m_regionBytes;
    struct FreeDeleter { void operator()(void* p) const; };
    std::unique_ptr<uint32_t, FreeDeleter> m_region;

    std::mutex m_headMutex;
    std::set<uint64_t> m_finishedAhead;  // finished sub-lists past the head (under m_headMutex)
    alignas(64) std::atomic<uint64_t> m_head{0};
    std::atomic<bool> m_aborted{false};
    std::atomic<uint64_t> m_claims{0}, m_reuses{0}, m_failures{0};
    std::atomic<uint64_t> m_stallNs{0}, m_maxStallNs{0}, m_frameWaitNs{0};
    std::atomic<size_t> m_peak{0};
    static constexpr size_t kMaxClaimSamples = size_t{1} << 20;
    std::unique_ptr<std::atomic<uint32_t>[]> m_claimSamples;
    std::atomic<size_t> m_claimSampleCount{0};
};

// Where a sub-list is linked into the stream: its slot in the main list (a JUMP to itself until
// the sub-list's first chunk is complete, then a CALL of it) and the kSyncWords after the slot
// that receive the strategy's list epilogue. Without a slot (unit tests) nothing is linked.
struct ListSlot {
    uint32_t* slot = nullptr;      // host address of the slot word
    uint32_t* epilogue = nullptr;  // host address of the epilogue words (right after the slot)
    uint32_t epilogueIo = 0;       // their IO offset
};

// Writes one sub-list through a CommandWriter, chaining chunks when one fills (DESIGN.md
// "Threads of a frame"), and streams it to the RSX chunk by chunk (docs/ALLOCATOR.md
// "Streaming"): every chunk ends in a tail word that is a JUMP to itself when the chunk is
// published; the chunk is linked into the stream (the slot patched into a CALL of the first
// chunk, or the previous chunk's tail patched into a JUMP to it) with a release store once its
// words are published, and the RSX, which may already be spinning on that word, goes on. So the
// RSX chases the writer, and a sub-list of any length needs at most two chunks at a time.
// Words are staged locally (the SPU's local store) and published with relaxed atomic stores (the
// DMA put) before the release store that links them.
//
// Chaining is per packet (libgcm's reserve callback): the writer's overflow handler is this
// class, so a command that does not fit in what is left of the chunk claims the next chunk and
// is written there, whole — callers write commands and never size them. A packet is never split
// across chunks. When the chain fails (no memory, the run aborted, a packet larger than a chunk)
// the command returns false and result() gives the reason. The one reservation a caller makes is
// embed()'s: the data and the commands that read it share a chunk.
class SubListWriter final : private cmdbuf::OverflowHandler {
public:
    SubListWriter(CommandAllocator& allocator, WriterId writer, ListSlot slot = {});
    SubListWriter(const SubListWriter&) = delete;
    SubListWriter& operator=(const SubListWriter&) = delete;
    // Takes the first chunk.
    Status begin();
    // Makes sure `words` more words fit in the current chunk (chaining a new one when not), so a
    // group of commands lands in one chunk. A request larger than a chunk can hold is an error
    // (kUsage: the block size is too small). Writing commands needs no ensure(): they chain.
    Status ensure(uint32_t words);
    // The writer: every command either fits in the current chunk or chains to the next one.
    cmdbuf::CommandWriter& writer() { return *m_writer; }
    // {} when `wrote` (the commands of a group all succeeded); else why they failed: the chain's
    // error (no memory, aborted, a packet larger than a chunk).
    Status result(bool wrote) const;
    // Per-frame GPU data (fragment-program descriptors and their constants) in the sub-list's own
    // memory: a JUMP over `data`, then `data`; returns the data's IO offset. The data and the next
    // `consumerWords` words — the commands that read it — go into the same chunk, so the data is
    // freed with its chunk by the fence at the start of the next chunk, which the back end
    // executes only after those draws completed (docs/ALLOCATOR.md "Root cause"). The caller
    // writes the consumer right after; embed() does that and checks it. The reuse checker proves at
    // run time that no draw reads data whose chunk was freed.
    Result<uint32_t> embedData(std::span<const uint32_t> data, uint32_t consumerWords);
    // embedData(), then `write(writer, dataIo)` — the consumer — with the writer's end at the
    // reservation's: a consumer that writes more than `consumerWords` (which would chain away from
    // its data) is a CHECK failure, so `consumerWords` must be computed (the helpers' word counts,
    // cmdbuf/gcm.h), never guessed. `write` returns false when a command failed.
    template <typename Write>
    Status embed(std::span<const uint32_t> data, uint32_t consumerWords, const Write& write) {
        auto io = embedData(data, consumerWords);
        if (!io) return io.error();
        beginConsumer(consumerWords);
        const bool wrote = write(*m_writer, *io);
        endConsumer();
        return result(wrote);
    }
    // Ends the sub-list with RETURN, writes the list epilogue after the slot and links the last
    // chunk. Also the way out after a failed chain: what was written so far is closed cleanly
    // (the caller reports the failure), so the RSX never waits on an abandoned chunk.
    Status finish();
    bool begun() const { return m_writer.has_value(); }
    bool linked() const { return m_linked; }  // the slot has been patched (the first chunk is live)

    uint32_t startOffset() const { return m_start; }  // IO offset of the sub-list (the CALL target)
    const Chunk& lastChunk() const { return m_chunk; }
    uint32_t chunks() const { return m_chunk.chain + 1; }
    uint64_t wordsWritten() const { return m_totalWords; }
    uint64_t dataWords() const { return m_dataWords; }  // of wordsWritten, embedded data

private:
    bool makeRoom(cmdbuf::CommandWriter& w, size_t words) override;
    // Ends the chunk with its tail and continues in a new chunk of room for `words` more.
    Status chain(uint32_t words);
    void openStaging();
    void beginConsumer(uint32_t words);
    void endConsumer();
    // Publishes the current chunk's staged words (and its last word, `tail`) and links it into
    // the stream.
    void publishAndLink(uint32_t tail);
    // The strategy's list epilogue into the words after the slot (frees the current chunk).
    void writeEpilogue();

    CommandAllocator& m_alloc;
    WriterId m_id;
    ListSlot m_slot;
    Chunk m_chunk;
    std::vector<uint32_t> m_staging;  // the chunk's words; the writer gets all but the last (the tail)
    std::optional<cmdbuf::CommandWriter> m_writer;
    uint32_t m_start = 0;
    uint32_t* m_prevTail = nullptr;  // host address of the linked chunk's tail (JUMP to itself)
    bool m_linked = false;
    bool m_closed = false;           // RETURN is in the stream: nothing more may be written
    std::optional<Error> m_error;    // why the last chain failed
    bool m_inConsumer = false;       // embed(): the writer's end is the consumer's reservation
    uint64_t m_totalWords = 0;
    uint64_t m_dataWords = 0;
};

}  // namespace cf::alloc
