#include "allocator/checker.h"

#include <cstdio>

#include "common/check.h"

namespace cf::alloc {

namespace {

const char* reasonText(Violation::Reason r) {
    switch (r) {
        case Violation::Reason::kOwned: return "it was still owned (not yet read by the RSX) by";
        case Violation::Reason::kBeingRead: return "the RSX front end was still reading it for";
        case Violation::Reason::kDraining: return "the RSX back end still had draws from it to execute for";
        case Violation::Reason::kReadAfterFree: return "";
        case Violation::Reason::kReadReclaimed: return "";
    }
    return "?";
}

std::string who(const ClaimInfo& c) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "frame %llu slot %u%s%.*s%s chain %u (claim #%llu, SPU %d)",
                  static_cast<unsigned long long>(c.writer.frame), c.writer.slot, c.writer.job.empty() ? "" : " (job '",
                  static_cast<int>(c.writer.job.size()), c.writer.job.data(), c.writer.job.empty() ? "" : "')", c.chain,
                  static_cast<unsigned long long>(c.claimNumber), c.writer.spu);
    return buf;
}

}  // namespace

std::string Violation::describe() const {
    char where[160];
    std::snprintf(where, sizeof where, "; RSX front end at batch %llu starting at 0x%x, back end after %llu ops",
                  static_cast<unsigned long long>(rsxBatch), rsxIo, static_cast<unsigned long long>(rsxOpsRetired));
    char mem[64];
    if (block >= 0) std::snprintf(mem, sizeof mem, "block %d (IO 0x%x)", block, claimIo);
    else std::snprintf(mem, sizeof mem, "chunk at IO 0x%x", claimIo);
    if (reason == Reason::kReadAfterFree || reason == Reason::kReadReclaimed) {
        char r[96];
        std::snprintf(r, sizeof r, "the RSX back end read [0x%x, +%u) of ", readIo, readBytes);
        std::string s = std::string(r) + mem + " (written by " + who(holder) + ")";
        s += reason == Reason::kReadAfterFree ? " after the RSX was done with that memory"
                                              : " after it had been handed to " + who(claimer);
        return s + where;
    }
    return std::string(mem) + " claimed by " + who(claimer) + " while " + reasonText(reason) + " " + who(holder) + where;
}

ReuseChecker::ReuseChecker(uint32_t ioBase, uint64_t regionBytes) : m_ioBase(ioBase), m_regionBytes(regionBytes) {
    CHECK_GT(regionBytes, 0u);
}

ReuseChecker::Map::iterator ReuseChecker::containing(uint32_t io) {
    auto it = m_live.upper_bound(io);
    if (it == m_live.begin()) return m_live.end();
    --it;
    return io < it->second.end ? it : m_live.end();
}

void ReuseChecker::record(Violation v) {
    ++m_violationCount;
    v.rsxIo = m_rsxIo;
    v.rsxBatch = m_batches;
    v.rsxOpsRetired = m_retired;
    if (m_kept.size() < kMaxKept) m_kept.push_back(std::move(v));
}

void ReuseChecker::onClaim(const ClaimInfo& info) {
    std::lock_guard lk(m_mutex);
    ++m_claims;
    const uint32_t end = info.io + info.bytes;
    // Every live claim that overlaps [io, end) is a violation; the new claim replaces them.
    auto it = m_live.lower_bound(info.io);
    if (it != m_live.begin()) {
        auto prev = std::prev(it);
        if (prev->second.end > info.io) it = prev;
    }
    while (it != m_live.end() && it->first < end) {
        Violation v;
        v.block = info.block;
        v.claimer = info;
        v.holder = it->second.info;
        v.claimIo = info.io;
        v.reason = it->second.state == State::kOwned     ? Violation::Reason::kOwned
                   : it->second.state == State::kReading ? Violation::Reason::kBeingRead
                                                         : Violation::Reason::kDraining;
        record(std::move(v));
        if (m_inClaim && it->first == m_current) m_inClaim = false;
        m_lastFreed[it->first] = it->second.info;
        it = m_live.erase(it);
    }
    m_live.emplace(info.io, Claim{end, State::kOwned, 0, info});
}

void ReuseChecker::onTrim(uint32_t io, uint32_t bytes) {
    std::lock_guard lk(m_mutex);
    auto it = m_live.find(io);
    if (it != m_live.end()) it->second.end = io + bytes;
}

void ReuseChecker::retireDrained() {
    while (!m_draining.empty() && m_draining.front().second <= m_retired) {
        auto it = m_live.find(m_draining.front().first);
        if (it != m_live.end() && it->second.state == State::kDraining && it->second.drainUntil == m_draining.front().second) {
            m_lastFreed[it->first] = it->second.info;
            m_live.erase(it);
        }
        m_draining.pop_front();
    }
}

void ReuseChecker::onFetch(uint32_t ioOffset, uint64_t opsIssued) {
    std::lock_guard lk(m_mutex);
    ++m_batches;
    m_rsxIo = ioOffset;
    auto it = containing(ioOffset);
    if (m_inClaim && it != m_live.end() && it->first == m_current) return;  // the same chunk, refetched
    if (m_inClaim) {
        // The front end left the chunk: what it queued from there is the back end's to finish.
        auto cur = m_live.find(m_current);
        if (cur != m_live.end() && cur->second.state == State::kReading) {
            cur->second.state = State::kDraining;
            cur->second.drainUntil = opsIssued;
            m_draining.emplace_back(m_current, opsIssued);
        }
        m_inClaim = false;
        retireDrained();
    }
    if (it != m_live.end()) {
        it->second.state = State::kReading;
        m_current = it->first;
        m_inClaim = true;
        ++m_blocksRead;
    }
}

void ReuseChecker::onRetire(uint64_t opsRetired) {
    std::lock_guard lk(m_mutex);
    m_retired = opsRetired;
    retireDrained();
}

void ReuseChecker::onRead(uint32_t io, uint32_t bytes) {
    if (!inRegion(io)) return;
    std::lock_guard lk(m_mutex);
    ++m_reads;
    auto it = containing(io);
    if (it == m_live.end() || it->second.state == State::kOwned) {
        Violation v;
        v.readIo = io;
        v.readBytes = bytes;
        if (it == m_live.end()) {
            v.reason = Violation::Reason::kReadAfterFree;
            v.claimIo = io;
            auto f = m_lastFreed.upper_bound(io);
            if (f != m_lastFreed.begin()) {
                --f;
                v.holder = f->second;
                v.block = f->second.block;
                v.claimIo = f->first;
            }
        } else {
            v.reason = Violation::Reason::kReadReclaimed;
            v.claimer = it->second.info;
            v.block = it->second.info.block;
            v.claimIo = it->first;
            if (auto f = m_lastFreed.find(it->first); f != m_lastFreed.end()) v.holder = f->second;
        }
        record(std::move(v));
    }
}

uint64_t ReuseChecker::violationCount() const {
    std::lock_guard lk(m_mutex);
    return m_violationCount;
}
uint64_t ReuseChecker::claims() const {
    std::lock_guard lk(m_mutex);
    return m_claims;
}
uint64_t ReuseChecker::blocksRead() const {
    std::lock_guard lk(m_mutex);
    return m_blocksRead;
}
uint64_t ReuseChecker::readsChecked() const {
    std::lock_guard lk(m_mutex);
    return m_reads;
}
std::vector<Violation> ReuseChecker::violations() const {
    std::lock_guard lk(m_mutex);
    return m_kept;
}

}  // namespace cf::alloc
