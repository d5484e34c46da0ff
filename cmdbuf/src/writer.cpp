#include "cmdbuf/writer.h"

#include <algorithm>

namespace cmdbuf {

bool CommandWriter::putArray(Method m, uint32_t first, std::span<const uint32_t> values) {
    const MethodInfo& info = methodInfo(m);
    CHECK_EQ(info.stride, 4u);
    CHECK_LE(first + values.size(), info.count);
    if (!reserve(wordsForData(values.size()))) return false;
    uint32_t reg = first;
    while (!values.empty()) {
        const size_t n = std::min<size_t>(values.size(), kMaxPacketCount);
        m_words[m_pos++] = methodHeader(info.address(reg), static_cast<uint32_t>(n));
        std::copy_n(values.begin(), n, m_words.begin() + static_cast<ptrdiff_t>(m_pos));
        m_pos += n;
        reg += static_cast<uint32_t>(n);
        values = values.subspan(n);
    }
    return true;
}

bool CommandWriter::putNonIncreasing(Method m, uint32_t index, std::span<const uint32_t> values) {
    const MethodInfo& info = methodInfo(m);
    CHECK_LT(index, info.count);
    if (!reserve(wordsForData(values.size()))) return false;
    while (!values.empty()) {
        const size_t n = std::min<size_t>(values.size(), kMaxPacketCount);
        m_words[m_pos++] = nonIncreasingHeader(info.address(index), static_cast<uint32_t>(n));
        std::copy_n(values.begin(), n, m_words.begin() + static_cast<ptrdiff_t>(m_pos));
        m_pos += n;
        values = values.subspan(n);
    }
    return true;
}

bool CommandWriter::putPacket(Method first, std::span<const uint32_t> values) {
    CHECK_LE(values.size(), kMaxPacketCount);
    const uint32_t start = methodInfo(first).address(0);
    for (size_t i = 0; i < values.size(); ++i) {
        const RegisterRef r = lookupRegister(start + 4 * static_cast<uint32_t>(i));
        CHECK_MSG(r.valid() && methodInfo(r.id()).stride == 4, "a packet over registers that are not consecutive methods");
    }
    if (!reserve(values.size() + 1)) return false;
    m_words[m_pos++] = methodHeader(start, static_cast<uint32_t>(values.size()));
    std::copy_n(values.begin(), values.size(), m_words.begin() + static_cast<ptrdiff_t>(m_pos));
    m_pos += values.size();
    return true;
}

bool CommandWriter::nop(size_t n) {
    if (!reserve(n)) return false;
    std::fill_n(m_words.begin() + static_cast<ptrdiff_t>(m_pos), n, 0u);
    m_pos += n;
    return true;
}

uint32_t CommandWriter::jumpToSelf() {
    const uint32_t at = offset();
    if (!putWord(oldJumpWord(at))) return ~0u;
    return at;
}

}  // namespace cmdbuf
