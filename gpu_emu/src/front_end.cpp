// The RSX's front end (thread "RSX FIFO"): fetch from get while get != put, flow control
// (JUMP/CALL/RETURN, a JUMP to itself as a spin), semaphore acquires and the other waits, the
// watchdog, and decoding into the register file. Method writes with side effects go to the
// handler table (method_handlers.cpp); back-end work is queued through push() (back_end.cpp).
#include <algorithm>
#include <cstring>

#include "backoff.h"
#include "rsx_impl.h"

namespace cf::gpu {

using cmdbuf::Method;
using detail::bump;
using detail::hex;
using detail::kMaxFlowRun;
using detail::kPrefetchWords;
using detail::nameThisThread;
using detail::nowNs;

bool Rsx::Impl::onUnknownMethod(size_t at, uint32_t address, uint32_t value) {
    return fail(FaultKind::kUnknownMethod, at,
                "no RSX method at register " + hex(address) + " (data word " + hex(value) + ")");
}

void Rsx::Impl::onInvalid(size_t at, uint32_t word) {
    fail(FaultKind::kInvalidCommand, at, "word " + hex(word) + " is neither a method header nor a flow word");
}

void Rsx::Impl::onJump(size_t at, uint32_t target, bool newStyle) {
    if (!countFlow(at)) return;
    bump(m_counters.jumps);
    const uint32_t self = addressOf(at);
    if (target == self) {
        if (!spinOnSelfJump(self, m_buf[at])) return;
        redirect(self);
        return;
    }
    if (!m_mem.translateIo(target, 4))
        return void(fail(FaultKind::kBadJumpTarget, at,
                         std::string(newStyle ? "new" : "old") + " JUMP to " + hex(target) +
                             ", which is not mapped in IO space"));
    redirect(target);
}

void Rsx::Impl::onCall(size_t at, uint32_t target) {
    if (!countFlow(at)) return;
    bump(m_counters.calls);
    if (m_callReturn)
        return void(fail(FaultKind::kNestedCall, at,
                         "CALL to " + hex(target) + " while the CALL from " + hex(*m_callReturn - 4) +
                             " is active (one level only)"));
    if (!m_mem.translateIo(target, 4))
        return void(fail(FaultKind::kBadJumpTarget, at, "CALL to " + hex(target) + ", which is not mapped in IO space"));
    m_callReturn = addressOf(at) + 4;
    redirect(target);
}

void Rsx::Impl::onReturn(size_t at) {
    if (!countFlow(at)) return;
    bump(m_counters.returns);
    if (!m_callReturn) return void(fail(FaultKind::kReturnWithoutCall, at, "RETURN with no active CALL"));
    const uint32_t back = *m_callReturn;
    m_callReturn.reset();
    redirect(back);
}

bool Rsx::Impl::countFlow(size_t at) {
    if (++m_flowRun > kMaxFlowRun) {
        fail(FaultKind::kHang, at, "JUMP/CALL loop: " + std::to_string(kMaxFlowRun) + " flow words without a command");
        return false;
    }
    return true;
}

bool Rsx::Impl::fail(FaultKind kind, size_t at, const std::string& message) {
    const uint32_t addr = addressOf(at);
    m_get.store(addr, std::memory_order_release);  // get points at the faulting word
    setFault(kind, addr, m_buf[at], message);
    m_failed = true;
    return false;
}

void Rsx::Impl::frontEndLoop() {
    nameThisThread(m_cfg.name + " FIFO");
    if (m_trace) m_trace->nameCurrentThread(m_cfg.name + " FIFO");
    while (true) {
        {
            // Idle: get == put (or faulted). m_fetch is touched by the host only here, under the lock.
            std::unique_lock lk(m_mutex);
            m_frontIdle = true;
            m_doneCv.notify_all();
            m_doorCv.wait(lk, [&] {
                return m_stop.load() || (!m_faulted.load() && m_put.load(std::memory_order_acquire) != m_fetch);
            });
            if (m_stop.load()) return;
            m_frontIdle = false;
        }
        while (!stopping()) {
            const uint32_t p = m_put.load(std::memory_order_acquire);
            if (m_fetch == p) break;
            runBatch(p);
        }
        // About to wait for put, or stopped by a fault: hand the pending ops over first
        // (back_end.cpp "The hand-over"; work queued before a fault still executes).
        if (!m_stop.load()) flushOps(detail::kAtFetch);
        if (!m_faulted.load()) m_get.store(m_fetch, std::memory_order_release);
    }
}

// Fetches up to kPrefetchWords from get (the RSX's own prefetch), decodes and executes them.
void Rsx::Impl::runBatch(uint32_t put) {
    const uint32_t start = m_fetch;
    const size_t contiguous = m_mem.ioContiguousBytes(start);
    if (contiguous == 0) {
        m_bufBase = start;
        m_buf[0] = 0;
        fail(FaultKind::kBadAddress, 0, "FIFO get " + hex(start) + " is not in mapped main memory");
        return;
    }
    // put may be behind get (a ring that wrapped through a JUMP) or in another region: then
    // the stream must leave this region by a JUMP before its end.
    const bool putHere = put > start && put - start <= contiguous;
    const size_t bytes = putHere ? put - start : contiguous;
    const size_t words = std::min(bytes / 4, kPrefetchWords);
    uint32_t* src = reinterpret_cast<uint32_t*>(m_mem.translateIo(start, words * 4));
    CHECK(src);
    // Acquire loads: a slot an SPU patched (release) is seen together with its sub-list.
    for (size_t i = 0; i < words; ++i) m_buf[i] = std::atomic_ref<uint32_t>(src[i]).load(std::memory_order_acquire);
    if (m_cfg.observer) m_cfg.observer->onFetchBatch(start, static_cast<uint32_t>(words * 4), m_issued);
    m_bufBase = start;
    m_failed = false;
    m_redirect = false;
    const uint64_t t0 = m_trace && m_trace->enabled() ? m_trace->nowNs() : 0;

    size_t at = 0;
    uint64_t flowWords = 0;
    while (at < words) {
        const size_t n = cmdbuf::decodePacket(std::span<const uint32_t>(m_buf.data() + at, words - at), *this, at);
        if (n == 0) {
            // The packet at `at` is longer than what was fetched.
            if (words * 4 < bytes) break;  // the prefetch was full: refetch from its header
            if (putHere) {                 // put lies inside the packet: wait for the rest
                m_fetch = addressOf(at);
                flush(at, flowWords);
                if (!flushOps(at)) return;
                waitForRestOfPacket(at, put);
                return;
            }
            fail(FaultKind::kBadAddress, at,
                 "packet of " + std::to_string(cmdbuf::headerCount(m_buf[at])) +
                     " words runs past the end of its mapped region");
            break;
        }
        if (m_failed) break;  // get already points at the faulting word
        const cmdbuf::WordType t = cmdbuf::classifyWord(m_buf[at]);
        if (t != cmdbuf::WordType::kIncreasingMethod && t != cmdbuf::WordType::kNonIncreasingMethod) ++flowWords;
        at += n;
        if (m_redirect) break;
        if (stopping()) break;
    }
    if (m_failed) {
        flush(at, flowWords);
        flushOps(at);  // work queued before the fault still executes
        return;
    }
    m_fetch = m_redirect ? m_redirectTo : addressOf(at);
    flush(at, flowWords);
    // Not every fetch batch hands its ops over: a JUMP ends a batch, and a frame of chained
    // blocks would wake a sleeping back end once per block (back_end.cpp "The hand-over").
    if (!handOverIfDue(detail::kAtFetch, at)) return;
    m_get.store(m_fetch, std::memory_order_release);  // published only after the words were consumed
    if (t0) m_trace->complete("fetch", "rsx", t0, m_trace->nowNs() - t0, {{"words", static_cast<int64_t>(at)}});
}

void Rsx::Impl::flush(size_t words, uint64_t flowWords) {
    bump(m_counters.wordsRead, words);
    bump(m_counters.methodWords, m_batchMethodWords);
    bump(m_counters.packets, m_batchPackets);
    bump(m_counters.nops, m_batchNops);
    addCycles(m_batchMethodWords * timing::kCyclesPerMethodWord + flowWords * timing::kCyclesPerFlowWord + m_batchNops);
    m_batchMethodWords = m_batchPackets = m_batchNops = 0;
}

// put lies inside a packet: the host has not finished writing it. Wait for put to move.
void Rsx::Impl::waitForRestOfPacket(size_t at, uint32_t put) {
    m_get.store(m_fetch, std::memory_order_release);
    std::unique_lock lk(m_mutex);
    const bool moved = m_doorCv.wait_for(lk, m_cfg.watchdog, [&] {
        return m_stop.load() || m_faulted.load() || m_put.load(std::memory_order_acquire) != put;
    });
    lk.unlock();
    if (!moved)
        fail(FaultKind::kHang, at,
             "packet at " + hex(m_fetch) + " needs " + std::to_string(cmdbuf::headerCount(m_buf[at])) +
                 " data words but put stays at " + hex(put));
}

// A JUMP to its own address: an unpatched slot. Wait (backing off to sleeps) until the word
// changes; the time is GPU starvation.
bool Rsx::Impl::spinOnSelfJump(uint32_t address, uint32_t word) {
    uint32_t* p = reinterpret_cast<uint32_t*>(m_mem.translateIo(address, 4));
    CHECK(p);
    if (!flushOps((address - m_bufBase) / 4)) return false;  // earlier work (fences!) must not wait for the slot
    m_get.store(address, std::memory_order_release);  // the host sees get parked on the slot
    const uint64_t t0 = nowNs();
    Backoff backoff;
    bool patched = false;
    while (!stopping()) {
        if (std::atomic_ref<uint32_t>(*p).load(std::memory_order_acquire) != word) {
            patched = true;
            break;
        }
        if (nowNs() - t0 > static_cast<uint64_t>(m_cfg.watchdog.count()) * 1000000) break;
        backoff.pause();
    }
    const uint64_t waited = nowNs() - t0;
    bump(m_counters.starvationNs, waited);
    if (m_trace) m_trace->complete("starvation (slot " + hex(address) + ")", "rsx.wait", m_trace->nowNs() - waited, waited);
    if (patched || stopping()) return patched;
    const size_t at = (address - m_bufBase) / 4;
    fail(FaultKind::kHang, at,
         "JUMP to itself at " + hex(address) + " was never patched (waited " +
             std::to_string(m_cfg.watchdog.count()) + " ms)");
    return false;
}

bool Rsx::Impl::acquire(size_t at, uint32_t offset, uint32_t value) {
    if (!checkLabelOffset(at, Method::NV406E_SEMAPHORE_OFFSET, offset)) return false;
    std::atomic<uint32_t>& label = m_mem.labelAt(offset);
    if (label.load(std::memory_order_acquire) == value) {
        // Met at once: still shown, so a handshake's acquire is in the trace whoever came first.
        if (m_trace && m_trace->enabled())
            m_trace->complete("SEMAPHORE_ACQUIRE label " + std::to_string(offset / kLabelStride), "rsx.wait", m_trace->nowNs(), 0,
                              {{"value", value}});
        return true;
    }
    if (!flushOps(at)) return false;
    m_get.store(addressOf(at), std::memory_order_release);  // get parked on the acquire
    const uint64_t t0 = nowNs();
    Backoff backoff;
    bool met = false;
    while (!stopping()) {
        if (label.load(std::memory_order_acquire) == value) {
            met = true;
            break;
        }
        if (nowNs() - t0 > static_cast<uint64_t>(m_cfg.watchdog.count()) * 1000000) break;
        backoff.pause();
    }
    const uint64_t waited = nowNs() - t0;
    bump(m_counters.acquireStallNs, waited);
    if (m_trace)
        m_trace->complete("SEMAPHORE_ACQUIRE label " + std::to_string(offset / kLabelStride), "rsx.wait",
                          m_trace->nowNs() - waited, waited, {{"value", value}});
    if (met || m_stop.load()) return met;
    if (m_faulted.load()) return false;
    return fail(FaultKind::kHang, at,
                "SEMAPHORE_ACQUIRE: label " + std::to_string(offset / kLabelStride) + " (offset " + hex(offset) +
                    ") never equalled " + hex(value) + " (it holds " + hex(label.load()) + ")");
}

// Waits until the back end has executed everything queued so far.
bool Rsx::Impl::drain(size_t at, const char* why) {
    if (!m_cfg.backEndThread) return true;
    if (!flushOps(at)) return false;
    const uint64_t t0 = nowNs();
    std::unique_lock lk(m_mutex);
    const uint64_t target = m_pushed;
    const bool done = m_doneCv.wait_for(lk, m_cfg.watchdog, [&] { return m_stop.load() || m_faulted.load() || m_completed >= target; });
    const uint64_t pending = m_pushed - m_completed;
    lk.unlock();
    bump(m_counters.drainNs, nowNs() - t0);
    if (m_stop.load() || m_faulted.load()) return false;
    if (!done)
        return fail(FaultKind::kHang, at,
                    std::string(why) + ": the back end did not finish its " + std::to_string(pending) +
                        " queued operations in time");
    return true;
}

// Queues back-end work. Ops collect in a local batch that is handed over once per FIFO batch,
// before every front-end wait, or when it grows large: one lock per batch, not per op.

}  // namespace cf::gpu
