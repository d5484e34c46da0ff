#include "cmdbuf/disasm.h"

#include <cstdio>
#include <sstream>

#include "cmdbuf/decoder.h"
#include "cmdbuf/method.h"

namespace cmdbuf {
namespace {

class Printer : public DecoderVisitor {
public:
    Printer(std::span<const uint32_t> words, std::ostream& out, uint32_t base)
        : m_words(words), m_out(out), m_base(base) {}

    void onNop(size_t at, uint32_t word) { line(at, {word}, "NOP"); }
    // A run of identical NOP words (padding), shown as one line.
    void nopRun(size_t at, size_t n) {
        stats.commands += n - 1;
        line(at, {m_words[at]}, "NOP x" + std::to_string(n) + " (through " + hex8(byteOffset(at + n - 1)) + ")");
    }
    void onPacket(size_t at, const PacketHeader& h) {
        m_packetAt = at;
        m_single = h.count == 1;
        if (m_single) return;  // printed together with its data word
        const RegisterRef r = lookupRegister(h.methodAddress);
        std::string text = r.valid() ? registerName(r.id(), r.index) : unknownName(h.methodAddress);
        text += h.nonIncreasing ? ": " + std::to_string(h.count) + " words, non-increasing"
                                : ": " + std::to_string(h.count) + " words";
        line(at, {h.word}, text, false);
    }
    bool onMethod(size_t at, const MethodCall& c) {
        text(at, registerName(c.method, c.index) + " " + formatFields(c.method, c.value), c.value, false);
        return true;
    }
    bool onUnknownMethod(size_t at, uint32_t address, uint32_t value) {
        char buf[64];
        std::snprintf(buf, sizeof buf, " 0x%08x  !! unknown method 0x%04x", value, address);
        text(at, unknownName(address) + buf, value, true);
        return true;
    }
    void onJump(size_t at, uint32_t target, bool newStyle) {
        char buf[96];
        const bool self = target == byteOffset(at);
        std::snprintf(buf, sizeof buf, "JUMP 0x%x%s%s", target, newStyle ? " (new)" : "", self ? " (to self: spin)" : "");
        line(at, {m_words[at]}, buf);
    }
    void onCall(size_t at, uint32_t target) {
        char buf[48];
        std::snprintf(buf, sizeof buf, "CALL 0x%x", target);
        line(at, {m_words[at]}, buf);
    }
    void onReturn(size_t at) { line(at, {m_words[at]}, "RETURN"); }
    void onInvalid(size_t at, uint32_t word) { line(at, {word}, "!! invalid command word", false, true); }

    void truncated(size_t at) {
        const uint32_t h = m_words[at];
        const std::string msg = "!! truncated packet: header wants " + std::to_string(headerCount(h)) +
                                " data words, " + std::to_string(m_words.size() - at - 1) + " remain";
        line(at, {h}, msg, false, true);
    }

    void orphan(size_t at) { line(at, {m_words[at]}, "!! data word of the truncated packet", false, true); }

    DisasmStats stats;

private:
    static std::string unknownName(uint32_t address) {
        char buf[32];
        std::snprintf(buf, sizeof buf, "METHOD_0x%04x", address);
        return buf;
    }
    static std::string hex8(uint32_t v) {
        char buf[16];
        std::snprintf(buf, sizeof buf, "0x%08x", v);
        return buf;
    }
    uint32_t byteOffset(size_t at) const { return m_base + static_cast<uint32_t>(at * 4); }

    // A data word: on the header's line for single-word packets, on its own line otherwise.
    void text(size_t at, const std::string& s, uint32_t value, bool flagged) {
        if (m_single) {
            line(m_packetAt, {m_words[m_packetAt], value}, s, true, flagged);
        } else {
            line(at, {value}, "  " + s, true, flagged);
        }
    }

    void line(size_t at, std::initializer_list<uint32_t> raw, const std::string& s, bool command = true,
              bool flagged = false) {
        char buf[48];
        std::snprintf(buf, sizeof buf, "%08x  ", byteOffset(at));
        std::string l = buf;
        std::string words;
        for (uint32_t w : raw) {
            std::snprintf(buf, sizeof buf, "%08x ", w);
            words += buf;
        }
        words.resize(19, ' ');
        l += words;
        l += s;
        m_out << l << '\n';
        if (command) ++stats.commands;
        if (flagged) ++stats.flagged;
    }

    std::span<const uint32_t> m_words;
    std::ostream& m_out;
    uint32_t m_base;
    size_t m_packetAt = 0;
    bool m_single = false;
};

}  // namespace

DisasmStats disassemble(std::span<const uint32_t> words, std::ostream& out, uint32_t baseOffset) {
    Printer p(words, out, baseOffset);
    size_t at = 0;
    while (at < words.size()) {
        const uint32_t w = words[at];
        if (classifyWord(w) == WordType::kIncreasingMethod && headerCount(w) == 0) {
            size_t run = 1;
            while (at + run < words.size() && words[at + run] == w) ++run;
            if (run > 1) {
                p.nopRun(at, run);
                at += run;
                continue;
            }
        }
        const size_t n = decodePacket(words.subspan(at), p, at);
        if (n == 0) {
            // The stream ends inside a packet: flag the header, then list what is left as words.
            p.truncated(at);
            for (size_t i = at + 1; i < words.size(); ++i) p.orphan(i);
            break;
        }
        at += n;
    }
    return p.stats;
}

std::string disassemble(std::span<const uint32_t> words, uint32_t baseOffset) {
    std::ostringstream s;
    disassemble(words, s, baseOffset);
    return s.str();
}

}  // namespace cmdbuf
