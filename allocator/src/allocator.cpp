#include "allocator/allocator.h"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <vector>

#if defined(__x86_64__) || defined(__i386__)
#include <x86intrin.h>
#endif

#include "cmdbuf/args.h"
#include "common/check.h"
#include "strategies.h"

namespace cf::alloc {

namespace {
constexpr size_t kIoMapGranularity = size_t{1} << 20;  // cellGcmMapMainMemory maps 1 MiB pages
}

std::string_view strategyName(StrategyKind k) {
    switch (k) {
        case StrategyKind::kFencedBlocks: return "blocks";
        case StrategyKind::kRing: return "ring";
        case StrategyKind::kDoubleBuffer: return "double";
    }
    return "?";
}

std::optional<StrategyKind> parseStrategy(std::string_view name) {
    for (StrategyKind k : {StrategyKind::kFencedBlocks, StrategyKind::kRing, StrategyKind::kDoubleBuffer})
        if (strategyName(k) == name) return k;
    return std::nullopt;
}

std::string_view injectionName(Injection i) {
    switch (i) {
        case Injection::kNone: return "none";
        case Injection::kEarlyFree: return "early-free";
        case Injection::kSkipFence: return "skip-fence";
        case Injection::kReuseUnfenced: return "reuse-unfenced";
    }
    return "?";
}

std::optional<Injection> parseInjection(std::string_view name) {
    for (Injection i : {Injection::kNone, Injection::kEarlyFree, Injection::kSkipFence, Injection::kReuseUnfenced})
        if (injectionName(i) == name) return i;
    return std::nullopt;
}

uint64_t ClaimTimer::ticks() {
#if defined(__x86_64__) || defined(__i386__)
    _mm_lfence();
    return __rdtsc();
#else
    return detail::nowNs();
#endif
}

double ClaimTimer::ticksPerNs() {
#if defined(__x86_64__) || defined(__i386__)
    static const double ratio = [] {
        using Clock = std::chrono::steady_clock;
        const auto c0 = Clock::now();
        const uint64_t t0 = ticks();
        Clock::time_point c1;
        do c1 = Clock::now();
        while (c1 - c0 < std::chrono::milliseconds(20));
        const uint64_t t1 = ticks();
        const double ns = std::chrono::duration<double, std::nano>(c1 - c0).count();
        return static_cast<double>(t1 - t0) / ns;
    }();
    return ratio;
#else
    return 1.0;
#endif
}

double ClaimTimer::overheadTicks() {
    static const double overhead = [] {
        std::vector<uint64_t> d(20000);
        for (uint64_t& x : d) {
            const uint64_t a = ticks();
            x = ticks() - a;
        }
        std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
        return static_cast<double>(d[d.size() / 2]);
    }();
    return overhead;
}

uint32_t ClaimTimer::toNs(uint64_t t) {
    const double ns = (static_cast<double>(t) - overheadTicks()) / ticksPerNs();
    return ns <= 0 ? 0u : static_cast<uint32_t>(std::min(ns + 0.5, static_cast<double>(UINT32_MAX)));
}

void CommandAllocator::FreeDeleter::operator()(void* p) const { std::free(p); }

CommandAllocator::CommandAllocator(const AllocatorConfig& config, FenceLabels& labels, size_t regionBytes)
    : m_config(config), m_labels(labels) {
    CHECK_EQ(config.ioBase % kIoMapGranularity, 0u);
    CHECK_GT(regionBytes, 0u);
    m_regionBytes = (regionBytes + kIoMapGranularity - 1) / kIoMapGranularity * kIoMapGranularity;
    void* p = std::aligned_alloc(4096, m_regionBytes);
    CHECK(p);
    std::memset(p, 0, m_regionBytes);
    m_region.reset(static_cast<uint32_t*>(p));
    if (config.measureClaims) {
        m_claimSamples = std::make_unique<std::atomic<uint32_t>[]>(kMaxClaimSamples);
        // Calibrate now (once per process), not in the middle of a run.
        (void)ClaimTimer::ticksPerNs();
        (void)ClaimTimer::overheadTicks();
    }
}

std::unique_ptr<CommandAllocator> CommandAllocator::create(const AllocatorConfig& config, FenceLabels& labels) {
    switch (config.kind) {
        case StrategyKind::kFencedBlocks: return detail::makeFencedBlocks(config, labels);
        case StrategyKind::kRing: return detail::makeRing(config, labels);
        case StrategyKind::kDoubleBuffer: return detail::makeDoubleBuffer(config, labels);
    }
    CHECK_MSG(false, "unknown allocator strategy");
    return nullptr;
}

AllocatorStats CommandAllocator::stats() const {
    AllocatorStats s;
    s.claims = m_claims.load();
    s.reuses = m_reuses.load();
    s.failures = m_failures.load();
    s.stallNs = m_stallNs.load();
    s.maxStallNs = m_maxStallNs.load();
    s.frameWaitNs = m_frameWaitNs.load();
    s.peakBytes = m_peak.load();
    if (m_claimSamples) {
        const size_t n = std::min(m_claimSampleCount.load(), kMaxClaimSamples);
        s.claimNs.reserve(n);
        for (size_t i = 0; i < n; ++i) s.claimNs.push_back(ClaimTimer::toNs(m_claimSamples[i].load(std::memory_order_relaxed)));
    }
    return s;
}

void CommandAllocator::recordStall(uint64_t ns) {
    m_stallNs.fetch_add(ns, std::memory_order_relaxed);
    uint64_t cur = m_maxStallNs.load(std::memory_order_relaxed);
    while (ns > cur && !m_maxStallNs.compare_exchange_weak(cur, ns, std::memory_order_relaxed)) {
    }
}

void CommandAllocator::recordClaimTicks(uint64_t ticks) {
    if (!m_claimSamples) return;
    const size_t i = m_claimSampleCount.fetch_add(1, std::memory_order_relaxed);
    if (i < kMaxClaimSamples) m_claimSamples[i].store(static_cast<uint32_t>(std::min<uint64_t>(ticks, UINT32_MAX)), std::memory_order_relaxed);
}

void CommandAllocator::notePeak(size_t bytes) {
    size_t cur = m_peak.load(std::memory_order_relaxed);
    while (bytes > cur && !m_peak.compare_exchange_weak(cur, bytes, std::memory_order_relaxed)) {
    }
}

void CommandAllocator::publish(uint32_t* dst, std::span<const uint32_t> words) {
    // The DMA put of a staged chunk. Relaxed is enough: the release store of the slot patch (or
    // of put) orders these before the RSX's acquire of that word.
    for (size_t i = 0; i < words.size(); ++i) std::atomic_ref<uint32_t>(dst[i]).store(words[i], std::memory_order_relaxed);
}

void CommandAllocator::writeBackEndLabel(cmdbuf::CommandWriter& w, uint32_t label, uint32_t value) {
    CHECK(w.put(cmdbuf::args::NV4097_SET_SEMAPHORE_OFFSET{label * kLabelStride}));
    CHECK(w.put(cmdbuf::args::NV4097_BACK_END_WRITE_SEMAPHORE_RELEASE{backEndArgument(value)}));
}

void CommandAllocator::padToSyncWords(cmdbuf::CommandWriter& w, size_t startSize) {
    const size_t used = w.size() - startSize;
    CHECK_LE(used, size_t{kSyncWords});
    CHECK(w.nop(kSyncWords - used));
}

void CommandAllocator::listFinished(uint64_t sequence) {
    std::lock_guard lk(m_headMutex);
    uint64_t h = m_head.load(std::memory_order_relaxed);
    if (sequence < h) return;  // already counted
    m_finishedAhead.insert(sequence);
    while (!m_finishedAhead.empty() && *m_finishedAhead.begin() == h) {
        m_finishedAhead.erase(m_finishedAhead.begin());
        ++h;
    }
    m_head.store(h, std::memory_order_release);
}

// --- SubListWriter ------------------------------------------------------------------------------

SubListWriter::SubListWriter(CommandAllocator& allocator, WriterId writer, ListSlot slot)
    : m_alloc(allocator), m_id(writer), m_slot(slot) {}

void SubListWriter::openStaging() {
    m_staging.assign(m_chunk.words, 0);
    // The chunk's last word is kept for its tail (JUMP to itself, then to the next chunk) or RETURN.
    const std::span<uint32_t> commands = std::span<uint32_t>(m_staging).first(m_chunk.words - 1);
    if (m_writer) {
        m_writer->rebind(commands, m_chunk.io);
    } else {
        m_writer.emplace(commands, m_chunk.io);
        m_writer->setOverflowHandler(this);
    }
}

void SubListWriter::beginConsumer(uint32_t words) {
    CHECK(!m_inConsumer);
    m_inConsumer = true;
    m_writer->setSpan(std::span<uint32_t>(m_staging).first(m_writer->size() + words));
}

void SubListWriter::endConsumer() {
    m_inConsumer = false;
    if (!m_closed) m_writer->setSpan(std::span<uint32_t>(m_staging).first(m_chunk.words - 1));
}

void SubListWriter::publishAndLink(uint32_t tail) {
    const size_t n = m_writer->size();
    m_staging[n] = tail;
    m_totalWords += n + 1;
    CommandAllocator::publish(m_chunk.host, std::span<const uint32_t>(m_staging).first(n + 1));
    // The link: a release store the RSX's acquire load pairs with — it sees the chunk's words
    // (and, for the last chunk, the epilogue after the slot) once it sees the link.
    if (m_prevTail) {
        std::atomic_ref<uint32_t>(*m_prevTail).store(cmdbuf::oldJumpWord(m_chunk.io), std::memory_order_release);
    } else if (m_slot.slot) {
        std::atomic_ref<uint32_t>(*m_slot.slot).store(cmdbuf::callWord(m_start), std::memory_order_release);
    }
    m_linked = true;
}

Status SubListWriter::begin() {
    CHECK(!m_writer);
    auto c = m_alloc.acquire(m_id, nullptr, 2 * CommandAllocator::kSyncWords + 2);
    if (!c) return c.error();
    m_chunk = *c;
    m_start = m_chunk.io;
    openStaging();
    m_alloc.writeChainPrologue(*m_writer, nullptr, m_chunk);
    return {};
}

Status SubListWriter::ensure(uint32_t words) {
    CHECK(m_writer);
    if (m_closed)
        return m_error ? Status(*m_error)
                       : Status(Error{"a sub-list written on after it was closed", "command memory", "", ExitCode::kCheckFailed});
    if (m_writer->fits(words)) return {};
    return chain(words);
}

bool SubListWriter::makeRoom(cmdbuf::CommandWriter& w, size_t words) {
    CHECK_EQ(&w, &*m_writer);
    if (m_closed) return false;
    // The commands that read embedded data must stay in its chunk (embed).
    CHECK_MSG(!m_inConsumer, "the commands that read embedded data outgrew the words embed() reserved for them");
    if (Status s = chain(static_cast<uint32_t>(words)); !s) {
        m_error = s.error();
        return false;
    }
    return true;
}

Status SubListWriter::result(bool wrote) const {
    if (wrote) return {};
    if (m_error) return *m_error;
    return Error{"a command did not fit", "command memory", "a command could not be written into the sub-list",
                 ExitCode::kCheckFailed};
}

Status SubListWriter::chain(uint32_t words) {
    const uint32_t need = words + 1 + 2 * CommandAllocator::kSyncWords;
    if (need > m_alloc.config().blockBytes / 4)
        return Error{"a block is too small", "command memory",
                     "a command group of " + std::to_string(words) + " words does not fit in a block of " +
                         std::to_string(m_alloc.config().blockBytes) + " bytes",
                     ExitCode::kUsage};
    // The chunk is complete: it ends in a tail — a JUMP to itself — and goes live before the next
    // chunk is claimed, so the RSX can execute it (and free its predecessor) while this writer
    // waits for memory: a writer never holds more than its current chunk against the RSX
    // (docs/ALLOCATOR.md "Progress").
    const uint32_t tailIo = m_writer->offset();
    const uint32_t used = static_cast<uint32_t>(m_writer->size()) + 1;
    publishAndLink(cmdbuf::oldJumpWord(tailIo));
    uint32_t* tail = m_chunk.host + (tailIo - m_chunk.io) / 4;
    auto next = m_alloc.acquire(m_id, &m_chunk, need);
    if (!next) {
        // No memory: the list ends here. The epilogue frees this chunk once the RSX returns, and
        // the tail becomes the RETURN (release: after the epilogue's words).
        writeEpilogue();
        std::atomic_ref<uint32_t>(*tail).store(cmdbuf::kReturnWord, std::memory_order_release);
        m_closed = true;
        m_alloc.finishList(m_id, m_chunk, used);
        m_writer->rebind({}, m_chunk.io);  // nothing more is written
        return next.error();
    }
    m_prevTail = tail;
    Chunk n = *next;
    n.chain = m_chunk.chain + 1;
    const Chunk previous = m_chunk;
    m_chunk = n;
    openStaging();
    m_alloc.writeChainPrologue(*m_writer, &previous, m_chunk);
    return {};
}

void SubListWriter::writeEpilogue() {
    if (!m_slot.epilogue) return;
    uint32_t tail[CommandAllocator::kSyncWords] = {};
    cmdbuf::CommandWriter tw(tail, m_slot.epilogueIo);
    m_alloc.writeListEpilogue(tw, m_chunk);
    CommandAllocator::publish(m_slot.epilogue, tail);
}

Result<uint32_t> SubListWriter::embedData(std::span<const uint32_t> data, uint32_t consumerWords) {
    if (Status s = ensure(static_cast<uint32_t>(data.size()) + 1 + consumerWords); !s) return s.error();
    const uint32_t after = m_writer->offset() + 4 * static_cast<uint32_t>(data.size() + 1);
    CHECK(m_writer->jump(after));
    const uint32_t at = m_writer->offset();
    for (uint32_t w : data) CHECK(m_writer->putWord(w));
    m_dataWords += data.size();
    return at;
}

Status SubListWriter::finish() {
    CHECK(m_writer);
    if (m_closed) return {};  // a failed chain already ended the list
    const uint32_t used = static_cast<uint32_t>(m_writer->size()) + 1;
    // The epilogue after the slot, before the link that makes the RETURN reachable.
    writeEpilogue();
    publishAndLink(cmdbuf::kReturnWord);
    m_prevTail = nullptr;
    m_closed = true;
    m_alloc.finishList(m_id, m_chunk, used);
    return {};
}

}  // namespace cf::alloc
