// The RSX's back end: the op queue the front end hands work over through, the back-end thread
// (thread "RSX back end") that executes it strictly in order, and what it executes — draws and
// clears (rasterized or counted), reports, back-end and texture-read labels, conditional
// rendering, blits.
#include <algorithm>
#include <cstring>

#include "rsx_impl.h"

namespace cf::gpu {

using detail::BackEndOp;
using detail::bump;
using detail::Condition;
using detail::DataRange;
using detail::hex;
using detail::kAtFetch;
using detail::kPrefetchWords;
using detail::nameThisThread;
using detail::nowNs;
namespace g = cmdbuf::gcm;

namespace {

// Back-end queue depth; a full queue stalls the front end (counted as drain time).
constexpr size_t kMaxQueuedOps = 4096;
// Draws, clears and blits the front end collects before handing them to the back end in one go
// (the cheap ops — labels, reports — do not count towards it: a fence per block costs no more
// hand-overs than a fence per frame).
constexpr size_t kHandOverOps = 64;
// Ops of any kind pending at most (a stream of nothing but labels and reports).
constexpr size_t kMaxPendingOps = 1024;

}  // namespace

// ---- the hand-over --------------------------------------------------------------------------
//
// The front end queues ops in m_pending (its own, no lock) and hands them to the back end in
// batches (flushOps: one lock, at most one wake-up, per batch). A batch is handed over
//   (a) once kHandOverOps draws, clears or blits are pending, or kPrefetchWords words were
//       consumed since the batch began (handOverIfDue, at the end of each fetch batch) — the
//       longest a back-end label waits in the front end while it keeps consuming: one fetch
//       batch's length, as when every fetch batch handed its ops over;
//   (b) before every wait of the front end: going idle (get == put), the spin on an unpatched
//       slot, SEMAPHORE_ACQUIRE, a packet put cuts short, SET_REFERENCE / WAIT_FOR_IDLE;
//   (c) on a fault (work queued before it still executes).
// So a fetch batch does not hand its ops over by itself: a stream of chained blocks (each
// block's JUMP ends a fetch batch) no longer wakes a sleeping back end once per block, and a
// back-end label per block adds an op to a batch, not a hand-over. An awake back end finds the
// next batch queued well before it drains the current one (64 draws take the front end a few
// microseconds, the back end far longer when it rasterizes).
//
// Why a reader spinning on a back-end label (an SPU waiting for a fence to free its block)
// always progresses. The label is in one of three places. (1) In m_pending: if the front end
// keeps consuming, (a) hands it over within kPrefetchWords words; if it stops — for whatever
// the reader may be holding back (an unpatched slot, put, a label it acquires) — (b) hands it
// over first. (2) In m_queue: the back end is awake or will be, by the handshake below. (3) In
// the back end's batch: it executes the batch to the end without waiting for the front end.
// The label is written after every earlier op completed — never earlier — and ops keep their
// stream order, so values land in the order the stream gives them.
//
// The wake-up handshake. The back end tests the queue and sets m_backEndAsleep under m_mutex,
// then sleeps on m_workCv (which releases m_mutex atomically), and tests again after every
// return from the wait; flushOps appends to the queue and reads m_backEndAsleep under the same
// m_mutex. Either the append comes first and the back end sees a non-empty queue and does not
// sleep, or the back end is asleep by the time flushOps holds the lock and flushOps notifies it
// (clearing the flag: the queue stays non-empty until the woken back end takes it, so it cannot
// go back to sleep unseen). No wake-up is lost.

// Front end: nothing is queued or running in the back end.
bool Rsx::Impl::backEndIdle() {
    if (!m_pending.empty()) return false;
    std::lock_guard lk(m_mutex);
    return m_queue.empty() && m_completed == m_pushed;
}

bool Rsx::Impl::push(size_t at, BackEndOp&& op) {
    ++m_issued;
    if (!m_cfg.backEndThread) {
        retireOp(op);
        return true;
    }
    const bool heavy = op.kind == BackEndOp::Kind::kDraw || op.kind == BackEndOp::Kind::kClear || op.kind == BackEndOp::Kind::kBlit;
    m_pending.push_back(std::move(op));
    if (heavy && ++m_pendingHeavy >= kHandOverOps) return flushOps(at);
    if (m_pending.size() >= kMaxPendingOps) return flushOps(at);
    return true;
}

// The end of a fetch batch of `words` words: hand the pending ops over when (a) says so.
bool Rsx::Impl::handOverIfDue(size_t at, size_t words) {
    if (m_pending.empty()) return true;
    m_pendingWords += words;
    return m_pendingWords < kPrefetchWords || flushOps(at);
}

bool Rsx::Impl::flushOps(size_t at) {
    if (m_pending.empty()) return true;
    std::unique_lock lk(m_mutex);
    if (m_queue.size() >= kMaxQueuedOps) {
        const uint64_t t0 = nowNs();
        const bool room = m_doneCv.wait_for(lk, m_cfg.watchdog, [&] {
            return m_stop.load() || m_faulted.load() || m_queue.size() < kMaxQueuedOps;
        });
        bump(m_counters.drainNs, nowNs() - t0);
        if (m_stop.load() || m_faulted.load()) return false;
        if (!room) {
            lk.unlock();
            if (at == kAtFetch) {  // going idle: no word to blame, get stays where the FIFO is
                m_get.store(m_fetch, std::memory_order_release);
                setFault(FaultKind::kHang, m_fetch, 0, "the back end's queue stayed full");
                m_failed = true;
                return false;
            }
            return fail(FaultKind::kHang, at, "the back end's queue stayed full");
        }
    }
    // Cleared by the waker: a second hand-over before the back end runs needs no second notify.
    const bool wake = m_backEndAsleep;
    if (wake) m_backEndAsleep = false;
    m_queue.insert(m_queue.end(), std::make_move_iterator(m_pending.begin()), std::make_move_iterator(m_pending.end()));
    m_pushed += m_pending.size();
    m_pending.clear();
    m_pendingHeavy = 0;
    m_pendingWords = 0;
    lk.unlock();
    bump(m_counters.backEndHandOvers);
    if (wake) {
        bump(m_counters.backEndWakeups);
        m_workCv.notify_one();
    }
    return true;
}

// ---- back end ---------------------------------------------------------------------------
void Rsx::Impl::backEndLoop() {
    nameThisThread(m_cfg.name + " back end");
    if (m_trace) m_trace->nameCurrentThread(m_cfg.name + " back end");
    std::vector<BackEndOp> batch;
    while (true) {
        {
            std::unique_lock lk(m_mutex);
            // The handshake's first half (see above): the queue tested and asleep set under
            // m_mutex, again after every return from the wait.
            while (!m_stop.load() && m_queue.empty()) {
                m_backEndAsleep = true;
                m_workCv.wait(lk);
            }
            m_backEndAsleep = false;
            if (m_stop.load()) return;
            batch.assign(std::make_move_iterator(m_queue.begin()), std::make_move_iterator(m_queue.end()));
            m_queue.clear();
        }
        for (const BackEndOp& op : batch) retireOp(op);
        {
            std::lock_guard lk(m_mutex);
            m_completed += batch.size();
        }
        m_doneCv.notify_all();
    }
}

uint32_t Rsx::Impl::reportValue(Location loc, uint32_t offset) const {
    if (loc == Location::kLocal) return m_mem.readReport(offset).value;
    const uint8_t* p = m_mem.translate(Location::kMain, kMainReportIoBase + offset, 16);
    if (!p) return 0;
    return std::atomic_ref<uint32_t>(*reinterpret_cast<uint32_t*>(const_cast<uint8_t*>(p) + 8)).load(std::memory_order_acquire);
}

bool Rsx::Impl::passes(const Condition& c) const {
    if (c.mode != g::RenderEnableMode::conditional) return true;
    if (c.decided) return c.pass;
    return reportValue(c.location, c.offset) != 0;  // every earlier report has landed
}

// Executes one op and tells the observer it is done (the op's memory reads are over).
void Rsx::Impl::retireOp(const BackEndOp& op) {
    executeOp(op);
    ++m_retired;
    if (m_cfg.observer) m_cfg.observer->onRetire(m_retired);
}

// The fragment program descriptor and its constants, as the draw is about to read them.
void Rsx::Impl::reportProgramRead(const BackEndOp& op) {
    const DrawState& s = *op.state;
    if (!s.hasFragmentProgram) return;
    const uint8_t* d = m_mem.translate(s.programLocation, s.programOffset, 8);
    if (!d) return;
    uint32_t count = 0;
    std::memcpy(&count, d + 4, 4);
    m_cfg.observer->onRead(s.programLocation, s.programOffset, 8 + std::min<uint32_t>(count, 4096) * 16);
}

void Rsx::Impl::executeOp(const BackEndOp& op) {
    switch (op.kind) {
        case BackEndOp::Kind::kDraw: {
            if (!passes(op.condition)) {
                bump(m_counters.drawsSkipped);
                return;
            }
            bump(m_counters.draws);
            bump(m_counters.drawsByPrimitive[op.draw.primitive]);
            if (m_cfg.observer) {
                for (const DataRange& r : op.reads) m_cfg.observer->onRead(r.location, r.offset, r.bytes);
                if (op.state) reportProgramRead(op);
            }
            bump(m_counters.vertices, op.draw.vertexCount);
            if (m_raster && op.state) {
                rasterize(op);
                return;
            }
            const uint64_t samples = m_cfg.sampleCounter ? m_cfg.sampleCounter(op.draw) : 0;
            bump(m_counters.samplesPassed, samples);
            if (m_zpassEnabled) m_zpassCount += samples;
            const double triangles = op.draw.primitive >= g::Primitive::TRIANGLES ? op.draw.vertexCount / 3.0 : 0.0;
            addCycles(static_cast<uint64_t>(timing::kCyclesPerDraw + op.draw.vertexCount * timing::kCyclesPerVertex +
                                            triangles * timing::kCyclesPerTriangle +
                                            static_cast<double>(samples) / timing::kSamplesPerCycleColor));
            return;
        }
        case BackEndOp::Kind::kClear:
            if (!passes(op.condition)) {
                bump(m_counters.clearsSkipped);
                return;
            }
            bump(m_counters.clears);
            if (m_raster && op.state) {
                DrawStats st;
                std::string error;
                if (!m_raster->clear(*op.state, m_mem, st, &error)) setFault(FaultKind::kBadAddress, op.get, 0, "CLEAR_SURFACE: " + error);
                addCycles(timing::kCyclesPerClear + static_cast<uint64_t>(static_cast<double>(st.clearedBytes) / timing::kBytesPerCycle));
                return;
            }
            addCycles(timing::kCyclesPerClear + static_cast<uint64_t>(static_cast<double>(op.clearBytes) / timing::kBytesPerCycle));
            return;
        case BackEndOp::Kind::kZpassEnable: m_zpassEnabled = op.a != 0; return;
        case BackEndOp::Kind::kClearReport:
            if (op.a == g::ReportType::ZPASS_PIXEL_CNT) m_zpassCount = 0;
            else m_zcullStats = {};  // any ZCULL_STATS type clears the four statistics
            return;
        case BackEndOp::Kind::kInvalidateZcull:
            if (m_raster) m_raster->invalidateZcull();
            return;
        case BackEndOp::Kind::kGetReport: {
            addCycles(timing::kCyclesPerReportWrite);
            // ZCULL statistics (docs/GPU_EMU.md "ZCULL"): cellframe's definitions, since Sony's are
            // not public — samples rejected, (triangle, block) pairs rejected and tested, and the
            // samples that went on to per-sample tests, while SET_ZCULL_STATS_ENABLE was on.
            uint64_t v = m_zpassCount;
            switch (op.b) {
                case g::ReportType::ZCULL_STATS: v = m_zcullStats.rejectedSamples; break;
                case g::ReportType::ZCULL_STATS1: v = m_zcullStats.pairsRejected; break;
                case g::ReportType::ZCULL_STATS2: v = m_zcullStats.pairsTested; break;
                case g::ReportType::ZCULL_STATS3: v = m_zcullStats.samplesTested; break;
                default: break;
            }
            ReportEntry e{gpuTimeNs(), static_cast<uint32_t>(std::min<uint64_t>(v, UINT32_MAX)), 0};
            if (op.location == Location::kLocal) {
                m_mem.writeReport(op.a, e);
            } else if (uint8_t* p = m_mem.translate(Location::kMain, kMainReportIoBase + op.a, 16)) {
                std::atomic_ref<uint64_t>(*reinterpret_cast<uint64_t*>(p)).store(e.timestamp, std::memory_order_relaxed);
                std::atomic_ref<uint32_t>(*reinterpret_cast<uint32_t*>(p + 12)).store(0, std::memory_order_relaxed);
                std::atomic_ref<uint32_t>(*reinterpret_cast<uint32_t*>(p + 8)).store(e.value, std::memory_order_release);
            }
            bump(m_counters.reportsWritten);
            return;
        }
        case BackEndOp::Kind::kBlit: {
            bump(m_counters.blits);
            if (!m_raster) return;  // the modelled-GPU mode counts blits only
            const bool tracing = m_trace && m_trace->enabled();
            const uint64_t t0 = tracing ? m_trace->nowNs() : 0;
            const BlitResult r = executeBlit(*op.blit, m_mem);
            if (tracing) {  // the copies between local and main memory (a handoff to the SPUs) show as themselves
                const BlitState& b = *op.blit;
                auto where = [](Location l) { return l == Location::kLocal ? "local" : "main"; };
                m_trace->complete(std::string("NV3089 blit ") + where(b.srcLocation) + " -> " + where(b.dstLocation) + " " +
                                      std::to_string(b.outW) + "x" + std::to_string(b.outH),
                                  "rsx", t0, m_trace->nowNs() - t0);
            }
            {  // the destination may be a zeta buffer: its ZCULL memory is stale
                const BlitState& b = *op.blit;
                const uint64_t rows = std::max(b.outY + b.outH, b.clipY + b.clipH);
                m_raster->memoryWritten(b.dstLocation, b.dstOffset, rows * b.dstPitch);
            }
            if (!r.ok) setFault(FaultKind::kBadAddress, op.get, 0, "NV3089 blit: " + r.error);
            addCycles(timing::kCyclesPerClear + static_cast<uint64_t>(static_cast<double>(r.pixels) * 8 / timing::kBytesPerCycle));
            return;
        }
        case BackEndOp::Kind::kBackEndLabel:
        case BackEndOp::Kind::kTextureLabel:
            addCycles(timing::kCyclesPerLabelWrite);
            m_mem.labelAt(op.a).store(op.b, std::memory_order_release);
            bump(op.kind == BackEndOp::Kind::kBackEndLabel ? m_counters.backEndLabelWrites : m_counters.textureLabelWrites);
            if (m_cfg.observer)
                m_cfg.observer->onLabelWrite(op.a / kLabelStride, op.b,
                                             op.kind == BackEndOp::Kind::kBackEndLabel ? LabelWriter::kBackEnd
                                                                                       : LabelWriter::kTextureRead);
            if (m_trace && m_trace->enabled())
                m_trace->instant("label " + std::to_string(op.a / kLabelStride) + " = " + hex(op.b), "rsx", m_trace->nowNs());
            return;
    }
}


void Rsx::Impl::rasterize(const BackEndOp& op) {
    DrawStats st;
    std::string error;
    if (!m_raster->draw(*op.state, m_mem, *m_cfg.programs, st, &error)) {
        setFault(FaultKind::kBadAddress, op.get, 0, "draw: " + error);
        return;
    }
    bump(m_counters.samplesPassed, st.samplesPassed);
    if (m_zpassEnabled) m_zpassCount += st.samplesPassed;
#define CF_COUNTER(Type, name, key, Draw, Observed, Rsx, Pass, doc) CF_COUNTER_IF_SUM_##Rsx(bump(m_counters.name, st.name);)
#include "gpu_emu/counters.inc"
#undef CF_COUNTER
    if (op.state->zcullStats) {
        m_zcullStats.rejectedSamples += st.zcullRejected;
        m_zcullStats.pairsRejected += st.zcullPairsRejected;
        m_zcullStats.pairsTested += st.zcullPairsTested;
        m_zcullStats.samplesTested += st.samplesTested;
    }
    const uint64_t cycles = timing::drawCycles(st);
    addCycles(cycles);
    if (m_cfg.observer) {
        DrawCounters d;
        d.sequence = op.draw.sequence;
        d.primitive = op.draw.primitive;
#define CF_COUNTER(Type, name, key, Draw, Observed, Rsx, Pass, doc) CF_COUNTER_IF_##Draw(CF_COUNTER_IF_##Observed(d.name = st.name;))
#include "gpu_emu/counters.inc"
#undef CF_COUNTER
        d.gpuCycles = cycles;
        m_cfg.observer->onDraw(d);
    }
}

}  // namespace cf::gpu
