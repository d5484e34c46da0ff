// The command-stream decoder: parses one packet and calls a visitor (Dolphin's OpcodeDecoder
// shape). The RSX's command processor, the disassembler and the tests are all visitors of this
// one decoder, so the word format is interpreted in exactly one place.
//
// decodePacket() never reads outside `words`. It returns how many words the packet used, or 0
// when `words` is empty or ends inside the packet (a partial packet: the caller fetches more
// and calls again). A visitor's onMethod / onUnknownMethod return false to stop in the middle of
// a packet (a fault); the return value then counts the words consumed up to and including the
// one that stopped it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "cmdbuf/method.h"
#include "cmdbuf/words.h"

namespace cmdbuf {

struct PacketHeader {
    uint32_t word;
    uint32_t methodAddress;  // bits 15:2, subchannel included
    uint32_t count;          // data words
    bool nonIncreasing;
};

// One data word delivered to a register.
struct MethodCall {
    uint32_t address;  // register address the word goes to
    Method method;
    uint32_t index;    // register index within the method (texture unit, attribute, constant…)
    uint32_t value;
};

// Default no-op visitor; derive and hide what you need (calls are resolved statically).
struct DecoderVisitor {
    void onNop(size_t /*at*/, uint32_t /*word*/) {}
    void onPacket(size_t /*at*/, const PacketHeader& /*header*/) {}
    bool onMethod(size_t /*at*/, const MethodCall& /*call*/) { return true; }
    bool onUnknownMethod(size_t /*at*/, uint32_t /*address*/, uint32_t /*value*/) { return true; }
    void onJump(size_t /*at*/, uint32_t /*target*/, bool /*newStyle*/) {}
    void onCall(size_t /*at*/, uint32_t /*target*/) {}
    void onReturn(size_t /*at*/) {}
    void onInvalid(size_t /*at*/, uint32_t /*word*/) {}
};

// `at` values passed to the visitor are word indices into `words` plus `base`.
template <typename Visitor>
size_t decodePacket(std::span<const uint32_t> words, Visitor& v, size_t base = 0) {
    if (words.empty()) return 0;
    const uint32_t w = words[0];
    switch (classifyWord(w)) {
        case WordType::kOldJump: v.onJump(base, w & kOldJumpTargetMask, false); return 1;
        case WordType::kNewJump: v.onJump(base, w & kNewJumpTargetMask, true); return 1;
        case WordType::kCall: v.onCall(base, w & kCallTargetMask); return 1;
        case WordType::kReturn: v.onReturn(base); return 1;
        case WordType::kInvalid: v.onInvalid(base, w); return 1;
        case WordType::kIncreasingMethod:
        case WordType::kNonIncreasingMethod: break;
    }
    const uint32_t count = headerCount(w);
    if (count == 0) {
        v.onNop(base, w);
        return 1;
    }
    if (words.size() - 1 < count) return 0;  // partial packet
    const bool nonInc = (w & kNonIncrementFlag) != 0;
    const uint32_t start = headerMethodAddress(w);
    v.onPacket(base, PacketHeader{w, start, count, nonInc});
    for (uint32_t i = 0; i < count; ++i) {
        const uint32_t address = nonInc ? start : ((start + 4u * i) & kMethodAddressMask);
        const uint32_t value = words[1 + i];
        const RegisterRef r = lookupRegister(address);
        const bool go = r.valid() ? v.onMethod(base + 1 + i, MethodCall{address, r.id(), r.index, value})
                                  : v.onUnknownMethod(base + 1 + i, address, value);
        if (!go) return 2 + i;
    }
    return 1 + count;
}

}  // namespace cmdbuf
