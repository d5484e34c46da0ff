#include "allocator/checker.h"

#include <cstdio>

#include "common/check.h"

namespace cf::alloc {

std::string Violation::describe() const {
    char buf[400];
    std::snprintf(buf, sizeof buf,
                  "block %u (IO 0x%x) claimed by frame %llu slot %u chain %u (claim #%llu, SPU %d) while %s "
                  "frame %llu slot %u chain %u (claim #%llu); RSX front end at batch %llu starting at 0x%x",
                  block, claimIo, static_cast<unsigned long long>(claimer.writer.frame), claimer.writer.slot,
                  claimer.chain, static_cast<unsigned long long>(claimer.claimNumber), claimer.writer.spu,
                  reason == Reason::kBeingRead ? "the RSX was still reading it for" : "it was still owned by",
                  static_cast<unsigned long long>(holder.writer.frame), holder.writer.slot, holder.chain,
                  static_cast<unsigned long long>(holder.claimNumber), static_cast<unsigned long long>(rsxBatch), rsxIo);
    return buf;
}

ReuseChecker::ReuseChecker(uint32_t ioBase, uint32_t blockBytes, uint32_t blockCount)
    : m_ioBase(ioBase), m_blockBytes(blockBytes), m_count(blockCount), m_blocks(blockCount) {
    CHECK_GT(blockBytes, 0u);
}

int64_t ReuseChecker::blockOf(uint32_t io) const {
    if (io < m_ioBase) return -1;
    const uint64_t b = (uint64_t{io} - m_ioBase) / m_blockBytes;
    return b < m_count ? static_cast<int64_t>(b) : -1;
}

void ReuseChecker::onClaim(uint32_t block, const ClaimInfo& info) {
    std::lock_guard lk(m_mutex);
    CHECK_LT(block, m_count);
    ++m_claims;
    Block& b = m_blocks[block];
    if (b.state != State::kIdle) {
        ++m_violationCount;
        if (m_kept.size() < kMaxKept) {
            Violation v;
            v.block = block;
            v.reason = b.state == State::kBeingRead ? Violation::Reason::kBeingRead : Violation::Reason::kOwned;
            v.claimer = info;
            v.holder = b.holder;
            v.claimIo = m_ioBase + block * m_blockBytes;
            v.rsxIo = m_rsxIo;
            v.rsxBatch = m_batches;
            m_kept.push_back(v);
        }
    }
    b.state = State::kOwned;
    b.holder = info;
}

void ReuseChecker::onFetch(uint32_t ioOffset) {
    std::lock_guard lk(m_mutex);
    ++m_batches;
    m_rsxIo = ioOffset;
    const int64_t b = blockOf(ioOffset);
    if (b == m_current) return;  // the same block, refetched (a block longer than one prefetch)
    if (m_current >= 0) m_blocks[static_cast<size_t>(m_current)].state = State::kIdle;
    m_current = b;
    if (b >= 0) {
        m_blocks[static_cast<size_t>(b)].state = State::kBeingRead;
        ++m_blocksRead;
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
std::vector<Violation> ReuseChecker::violations() const {
    std::lock_guard lk(m_mutex);
    return m_kept;
}

}  // namespace cf::alloc
