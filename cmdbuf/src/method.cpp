#include "cmdbuf/method.h"

#include <charconv>
#include <cstdio>
#include <cstring>
#include <string_view>
#include <unordered_map>

#include "common/check.h"

namespace cmdbuf {
namespace {

// Per-method field tables.
#define CF_FIELD(name, hi, lo, Kind, Table) FieldInfo{#name, hi, lo, FieldKind::Kind, #Table},
#define CF_METHOD(NAME, offset, count, stride, FIELDS) constexpr FieldInfo k##NAME##Fields[] = {FIELDS};
#include "cmdbuf/methods.inc"
#undef CF_METHOD
#undef CF_FIELD

constexpr uint32_t unionMask(std::span<const FieldInfo> fields) {
    uint32_t m = 0;
    for (const FieldInfo& f : fields) m |= f.mask();
    return m;
}

// Fields of one method must not overlap and must lie inside the word; checked at compile time.
constexpr bool fieldsAreDisjoint(std::span<const FieldInfo> fields) {
    uint32_t seen = 0;
    for (const FieldInfo& f : fields) {
        if (f.hi > 31 || f.lo > f.hi) return false;
        if (seen & f.mask()) return false;
        seen |= f.mask();
    }
    return true;
}

#define CF_FIELD(name, hi, lo, Kind, Table)
#define CF_METHOD(NAME, offset, count, stride, FIELDS) \
    static_assert(fieldsAreDisjoint(k##NAME##Fields), #NAME ": fields overlap or leave the word");
#include "cmdbuf/methods.inc"
#undef CF_METHOD
#undef CF_FIELD

constexpr MethodInfo kMethods[] = {
#define CF_FIELD(name, hi, lo, Kind, Table)
#define CF_METHOD(NAME, offset, count, stride, FIELDS) \
    MethodInfo{#NAME, offset, count, stride, k##NAME##Fields, unionMask(k##NAME##Fields)},
#include "cmdbuf/methods.inc"
#undef CF_METHOD
#undef CF_FIELD
};
static_assert(std::size(kMethods) == kMethodCount);

// Building the table at compile time makes a collision (two methods claiming one register, or
// a misaligned offset) a compile error: the throw is not a constant expression.
constexpr std::array<RegisterRef, kRegisterSlots> buildRegisterTable() {
    std::array<RegisterRef, kRegisterSlots> t{};
    for (RegisterRef& r : t) r = {RegisterRef::kNoMethod, 0};
    for (size_t m = 0; m < kMethodCount; ++m) {
        const MethodInfo& info = kMethods[m];
        if (info.offset % 4 != 0 || info.stride % 4 != 0 || info.count == 0) throw "bad method offset/stride";
        for (uint32_t i = 0; i < info.count; ++i) {
            const uint32_t a = info.address(i);
            if (a >= 0x10000) throw "method register out of range";
            if (t[a >> 2].valid()) throw "two methods claim one register";
            t[a >> 2] = {static_cast<uint16_t>(m), static_cast<uint16_t>(i)};
        }
    }
    return t;
}

struct EnumEntry {
    const char* table;
    uint32_t value;
    const char* name;
};
constexpr EnumEntry kEnumEntries[] = {
#define CF_ENUM(Table, value, NAME) {#Table, value, #NAME},
#include "cmdbuf/enums.inc"
#undef CF_ENUM
};

std::string hex(uint32_t v) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "0x%x", v);
    return buf;
}

std::string shortest(double v) {
    char buf[32];
    auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
    CHECK(ec == std::errc());
    return std::string(buf, end);
}

std::string formatValue(const FieldInfo& f, uint32_t word, bool single) {
    const uint32_t raw = f.extract(word);
    switch (f.kind) {
        case FieldKind::Uint: return std::to_string(raw);
        case FieldKind::Hex: return hex(raw);
        case FieldKind::Bool: return single ? (raw ? "true" : "false") : (raw ? "1" : "0");
        case FieldKind::Float: {
            char buf[32];
            auto [end, ec] = std::to_chars(buf, buf + sizeof buf, std::bit_cast<float>(word));
            CHECK(ec == std::errc());
            return std::string(buf, end);
        }
        case FieldKind::Enum:
        case FieldKind::EnumBare: {
            const char* n = enumName(f.enumTable, raw);
            return n ? std::string(n) : hex(raw) + "?";
        }
        case FieldKind::Address: return hex(word & f.mask());
        case FieldKind::CountMinus1: return std::to_string(raw + 1);
        case FieldKind::Bytes: return std::to_string(raw) + "B";
        case FieldKind::Fixed4: return shortest(raw / 16.0);
        case FieldKind::Fixed8: return shortest(raw / 256.0);
        case FieldKind::Fixed20: return shortest(raw / 1048576.0);
    }
    return hex(raw);
}

}  // namespace

const std::array<RegisterRef, kRegisterSlots> kRegisterTable = buildRegisterTable();

const MethodInfo& methodInfo(Method m) {
    const auto i = static_cast<size_t>(m);
    CHECK_LT(i, kMethodCount);
    return kMethods[i];
}

std::span<const MethodInfo> allMethods() { return kMethods; }

const char* enumName(const char* table, uint32_t value) {
    using Key = std::pair<std::string_view, uint32_t>;
    struct KeyHash {
        size_t operator()(const Key& k) const { return std::hash<std::string_view>{}(k.first) ^ (k.second * 0x9E3779B1u); }
    };
    static const auto* const kIndex = [] {
        auto* m = new std::unordered_map<Key, const char*, KeyHash>();
        for (const EnumEntry& e : kEnumEntries) m->emplace(Key{e.table, e.value}, e.name);
        return m;
    }();
    auto it = kIndex->find(Key{table, value});
    return it == kIndex->end() ? nullptr : it->second;
}

std::string registerName(Method m, uint32_t index) {
    const MethodInfo& info = methodInfo(m);
    if (info.count == 1) return info.name;
    return std::string(info.name) + "[" + std::to_string(index) + "]";
}

std::string formatFields(Method m, uint32_t word) {
    const MethodInfo& info = methodInfo(m);
    const bool single = info.fields.size() == 1;
    std::string out;
    for (const FieldInfo& f : info.fields) {
        if (!out.empty()) out += ' ';
        if (!single && f.kind != FieldKind::EnumBare) {
            out += f.name;
            out += '=';
        }
        out += formatValue(f, word, single);
    }
    if (const uint32_t rest = word & ~info.fieldMask) {
        out += " unknown_bits=" + hex(rest);
    }
    return out;
}

}  // namespace cmdbuf
