// The RSX command-word format (NV40 DMA pusher): method headers and flow-control words.
//
// Sources: envytools docs/hw/fifo/dma-pusher.rst; RPCS3 RSXFIFO.cpp; PSL1GHT rsx_internal.h.
//   method header      (count << 18) | (subchannel << 13) | method_offset   (count: 11 bits)
//   non-increasing     the same | 0x40000000: every data word goes to the same register
//   old JUMP           0x20000000 | target      (target bits 28:2)
//   new JUMP           target | 1
//   CALL               target | 2               (one level only)
//   RETURN             0x00020000
//   NOP                a method header with count 0 (the zero word is one)
#pragma once

#include <cstdint>

namespace cmdbuf {

inline constexpr uint32_t kMaxPacketCount = 0x7FF;       // 11-bit count field, bits 28:18
inline constexpr uint32_t kCountShift = 18;
inline constexpr uint32_t kMethodAddressMask = 0xFFFC;   // bits 15:2, subchannel included
inline constexpr uint32_t kNonIncrementFlag = 0x40000000;
inline constexpr uint32_t kReturnWord = 0x00020000;
inline constexpr uint32_t kOldJumpTargetMask = 0x1FFFFFFC;
// envytools gives CALL targets as bits 31:2; RPCS3 masks them with 0x1FFFFFFC because a hardware
// test showed the top three bits ignored. cellframe follows the hardware test.
inline constexpr uint32_t kCallTargetMask = 0x1FFFFFFC;
inline constexpr uint32_t kNewJumpTargetMask = 0xFFFFFFFC;

enum class WordType : uint8_t {
    kIncreasingMethod,     // header; count == 0 is a NOP
    kNonIncreasingMethod,  // header with 0x40000000
    kOldJump,
    kNewJump,
    kCall,
    kReturn,
    kInvalid,              // none of the above (reserved bits set)
};

constexpr uint32_t methodHeader(uint32_t methodAddress, uint32_t count) {
    return (count << kCountShift) | (methodAddress & kMethodAddressMask);
}
constexpr uint32_t nonIncreasingHeader(uint32_t methodAddress, uint32_t count) {
    return kNonIncrementFlag | methodHeader(methodAddress, count);
}
constexpr uint32_t oldJumpWord(uint32_t target) { return 0x20000000u | (target & kOldJumpTargetMask); }
constexpr uint32_t newJumpWord(uint32_t target) { return (target & kNewJumpTargetMask) | 1u; }
constexpr uint32_t callWord(uint32_t target) { return (target & kCallTargetMask) | 2u; }

constexpr WordType classifyWord(uint32_t w) {
    if ((w & 0xE0000003u) == 0x20000000u) return WordType::kOldJump;
    if ((w & 3u) == 2u) return WordType::kCall;
    if ((w & 3u) == 1u) return WordType::kNewJump;
    if (w == kReturnWord) return WordType::kReturn;
    if ((w & 0xE0030003u) == 0u) return WordType::kIncreasingMethod;
    if ((w & 0xE0030003u) == kNonIncrementFlag) return WordType::kNonIncreasingMethod;
    return WordType::kInvalid;
}

constexpr uint32_t headerCount(uint32_t header) { return (header >> kCountShift) & kMaxPacketCount; }
constexpr uint32_t headerMethodAddress(uint32_t header) { return header & kMethodAddressMask; }
constexpr uint32_t headerSubchannel(uint32_t header) { return (header >> 13) & 7u; }

constexpr uint32_t jumpTarget(uint32_t w) {
    switch (classifyWord(w)) {
        case WordType::kOldJump: return w & kOldJumpTargetMask;
        case WordType::kNewJump: return w & kNewJumpTargetMask;
        case WordType::kCall: return w & kCallTargetMask;
        default: return 0;
    }
}

}  // namespace cmdbuf
