// CommandWriter: encodes typed RSX commands into a caller-provided span of words.
//
// It never writes past the end of its span. Every call first checks that the whole command fits;
// if not, it writes nothing, returns false and sets overflowed(). Use wordsFor*() to ask how
// much space a command needs before writing it, so an allocator can chain a new block first
// (the block's last words are then a JUMP to the next block).
//
// A writer may have an overflow handler (libgcm's reserve callback): when a command does not fit,
// the handler is asked to make room — SubListWriter ends the chunk with a JUMP to a new one and
// rebind()s the writer to it — and the command is written there, whole. A packet is never split.
//
// Offsets: `baseOffset` is the RSX IO offset of words[0], so jumpToSelf() and offset() give
// addresses the RSX understands.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "cmdbuf/args.h"
#include "cmdbuf/method.h"
#include "cmdbuf/words.h"
#include "common/check.h"

namespace cmdbuf {

class CommandWriter;

// Called when a command of `words` words does not fit in what is left of the writer's span.
// Returns true once it fits (the handler rebind()s the writer to new memory); false to fail the
// command. Commands the handler itself writes through the writer do not call it again.
class OverflowHandler {
public:
    virtual ~OverflowHandler() = default;
    virtual bool makeRoom(CommandWriter& w, size_t words) = 0;
};

class CommandWriter {
public:
    explicit CommandWriter(std::span<uint32_t> words, uint32_t baseOffset = 0)
        : m_words(words), m_base(baseOffset) {}

    // Words a packet of `n` data words needs (split into 2047-word packets when longer).
    static constexpr size_t wordsForData(size_t n) { return n + (n + kMaxPacketCount - 1) / kMaxPacketCount; }
    static constexpr size_t wordsForMethod() { return 2; }
    static constexpr size_t wordsForFlow() { return 1; }

    // One register write: header + one data word. `index` selects the register of an array
    // method (texture unit, vertex attribute, …).
    template <typename Args>
    [[nodiscard]] bool put(const Args& a, uint32_t index = 0) {
        return putRaw(Args::kMethod, index, a.pack());
    }
    [[nodiscard]] bool putRaw(Method m, uint32_t index, uint32_t value) {
        const MethodInfo& info = methodInfo(m);
        CHECK_LT(index, info.count);
        if (!reserve(2)) return false;
        m_words[m_pos++] = methodHeader(info.address(index), 1);
        m_words[m_pos++] = value;
        return true;
    }
    // Consecutive registers of one method, starting at `first` (increasing header). The method's
    // registers must be contiguous (stride 4) and the run must stay inside the method.
    [[nodiscard]] bool putArray(Method m, uint32_t first, std::span<const uint32_t> values);
    // Every value to the same register (non-increasing header), e.g. batched DRAW_ARRAYS.
    [[nodiscard]] bool putNonIncreasing(Method m, uint32_t index, std::span<const uint32_t> values);
    // One increasing packet of `values` from register `first` over consecutive registers of
    // different methods (e.g. SET_SEMAPHORE_OFFSET + BACK_END_WRITE_SEMAPHORE_RELEASE); each
    // register the packet reaches must be a method with stride 4 registers. At most 2047 values.
    [[nodiscard]] bool putPacket(Method first, std::span<const uint32_t> values);

    [[nodiscard]] bool jump(uint32_t target) { return putWord(oldJumpWord(target)); }
    [[nodiscard]] bool jumpNew(uint32_t target) { return putWord(newJumpWord(target)); }
    [[nodiscard]] bool call(uint32_t target) { return putWord(callWord(target)); }
    [[nodiscard]] bool ret() { return putWord(kReturnWord); }
    [[nodiscard]] bool nop(size_t n = 1);
    // A JUMP to its own address: the RSX spins there until the word is patched. Returns the
    // word's IO offset, or ~0u when there was no room.
    uint32_t jumpToSelf();
    // A raw word, e.g. data the caller encoded itself.
    [[nodiscard]] bool putWord(uint32_t w) {
        if (!reserve(1)) return false;
        m_words[m_pos++] = w;
        return true;
    }

    size_t size() const { return m_pos; }                 // words written
    size_t capacity() const { return m_words.size(); }
    size_t remaining() const { return m_words.size() - m_pos; }
    bool fits(size_t words) const { return words <= remaining(); }
    bool overflowed() const { return m_overflowed; }
    uint32_t offset() const { return m_base + static_cast<uint32_t>(m_pos * 4); }  // IO offset of the next word
    uint32_t baseOffset() const { return m_base; }
    std::span<const uint32_t> written() const { return m_words.first(m_pos); }

    void setOverflowHandler(OverflowHandler* h) { m_handler = h; }
    // Goes on writing at the start of `words` (IO offset `baseOffset`); what was written stays
    // where it is. size(), written() and offset() then speak of the new span.
    void rebind(std::span<uint32_t> words, uint32_t baseOffset) {
        m_words = words;
        m_base = baseOffset;
        m_pos = 0;
    }

    // The same memory with another end (e.g. a reservation's): keeps what was written.
    void setSpan(std::span<uint32_t> words) {
        CHECK(words.data() == m_words.data());
        CHECK_LE(m_pos, words.size());
        m_words = words;
    }

private:
    bool reserve(size_t n) {
        if (n <= remaining()) return true;
        if (m_handler && !m_inHandler) {
            m_inHandler = true;
            const bool made = m_handler->makeRoom(*this, n);
            m_inHandler = false;
            if (made && n <= remaining()) return true;
        }
        m_overflowed = true;
        return false;
    }

    std::span<uint32_t> m_words;
    uint32_t m_base;
    size_t m_pos = 0;
    bool m_overflowed = false;
    OverflowHandler* m_handler = nullptr;
    bool m_inHandler = false;
};

}  // namespace cmdbuf
