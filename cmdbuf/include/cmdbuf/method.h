// Metadata of the RSX methods, derived from methods.inc: the Method enum, names, offsets,
// argument counts, bit fields, register lookup, and the libgcm constants of enums.inc.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>

namespace cmdbuf {

enum class Method : uint16_t {
#define CF_FIELD(name, hi, lo, Kind, Table)
#define CF_METHOD(NAME, offset, count, stride, FIELDS) NAME,
#include "cmdbuf/methods.inc"
#undef CF_METHOD
#undef CF_FIELD
    kCount
};
inline constexpr size_t kMethodCount = static_cast<size_t>(Method::kCount);

// The libgcm constants, as cmdbuf::gcm::Table::NAME (e.g. gcm::CompareFunc::LEQUAL).
namespace gcm {
#define CF_ENUM(Table, value, NAME) namespace Table { inline constexpr uint32_t NAME = value; }
#include "cmdbuf/enums.inc"
#undef CF_ENUM
}  // namespace gcm

enum class FieldKind : uint8_t {
    Uint, Hex, Bool, Float, Enum, EnumBare, Address, CountMinus1, Bytes, Fixed4, Fixed8, Fixed20
};

struct FieldInfo {
    const char* name;
    uint8_t hi;
    uint8_t lo;
    FieldKind kind;
    const char* enumTable;  // "None" unless kind is Enum / EnumBare

    constexpr uint32_t mask() const {  // the field's bits, in place
        return static_cast<uint32_t>(((uint64_t{1} << (hi - lo + 1)) - 1) << lo);
    }
    constexpr uint32_t extract(uint32_t word) const { return (word & mask()) >> lo; }  // raw bits
};

struct MethodInfo {
    const char* name;
    uint16_t offset;   // byte offset incl. subchannel (header bits 15:2)
    uint16_t count;    // number of registers (argument count)
    uint16_t stride;   // bytes between registers
    std::span<const FieldInfo> fields;
    uint32_t fieldMask;  // union of the fields' bits

    constexpr uint32_t address(uint32_t index) const { return offset + index * stride; }
};

const MethodInfo& methodInfo(Method m);
std::span<const MethodInfo> allMethods();

// What a register address (header bits 15:2) names. The channel methods (NV406E, offsets below
// 0x100) are accepted on every subchannel, as the puller handles them before the engines.
struct RegisterRef {
    uint16_t method;  // a Method, or kNoMethod
    uint16_t index;
    static constexpr uint16_t kNoMethod = 0xFFFF;
    constexpr bool valid() const { return method != kNoMethod; }
    constexpr Method id() const { return static_cast<Method>(method); }
};
inline constexpr size_t kRegisterSlots = 0x10000 / 4;
extern const std::array<RegisterRef, kRegisterSlots> kRegisterTable;

inline RegisterRef lookupRegister(uint32_t address) {
    const uint32_t a = address & 0xFFFCu;
    RegisterRef r = kRegisterTable[a >> 2];
    if (!r.valid() && (a & 0x1FFFu) >= 0x40u && (a & 0x1FFFu) < 0x100u) r = kRegisterTable[(a & 0x1FFFu) >> 2];
    return r;
}

// Name of a libgcm constant (enums.inc), or nullptr when `value` is not in `table`.
const char* enumName(const char* table, uint32_t value);

// "NV4097_SET_DEPTH_BOUNDS_MIN" or, for arrays, "NV4097_SET_TEXTURE_OFFSET[3]".
std::string registerName(Method m, uint32_t index);
// The decoded fields of one word with units, e.g. "0.25", "conditional report=0x40",
// "rgb=SRC_ALPHA alpha=ONE". Bits outside every field are shown as "unknown_bits=0x…".
std::string formatFields(Method m, uint32_t word);

}  // namespace cmdbuf
