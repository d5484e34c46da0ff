// Typed arguments of every RSX method, derived from methods.inc.
//
//   cmdbuf::args::NV4097_SET_DEPTH_BOUNDS_MIN{.value = 0.25f}.pack()  ->  0x3E800000
//   cmdbuf::args::NV4097_SET_SURFACE_FORMAT::unpack(word).antialias
//
// Each struct has one member per field (float for Float, bool for Bool, uint32_t otherwise),
// pack() (fields -> word; out-of-range bits are dropped) and unpack() (word -> fields).
// CountMinus1 fields hold the real count (1..256 for DRAW_ARRAYS); Address fields hold the byte
// offset with its low bits zero; Fixed fields hold the raw fixed-point integer.
#pragma once

#include <bit>
#include <cstdint>

#include "cmdbuf/method.h"

namespace cmdbuf::args {

namespace detail {
template <FieldKind K> struct FieldType { using type = uint32_t; };
template <> struct FieldType<FieldKind::Float> { using type = float; };
template <> struct FieldType<FieldKind::Bool> { using type = bool; };

constexpr uint32_t widthMask(int hi, int lo) { return static_cast<uint32_t>((uint64_t{1} << (hi - lo + 1)) - 1); }

template <FieldKind K, int Hi, int Lo>
constexpr uint32_t pack(typename FieldType<K>::type v) {
    if constexpr (K == FieldKind::Float) {
        return std::bit_cast<uint32_t>(v);
    } else if constexpr (K == FieldKind::Address) {
        return v & (widthMask(Hi, Lo) << Lo);
    } else if constexpr (K == FieldKind::CountMinus1) {
        return ((v - 1u) & widthMask(Hi, Lo)) << Lo;
    } else if constexpr (K == FieldKind::Bool) {
        return (v ? 1u : 0u) << Lo;
    } else {
        return (v & widthMask(Hi, Lo)) << Lo;
    }
}

template <FieldKind K, int Hi, int Lo>
constexpr typename FieldType<K>::type unpack(uint32_t w) {
    if constexpr (K == FieldKind::Float) {
        return std::bit_cast<float>(w);
    } else if constexpr (K == FieldKind::Address) {
        return w & (widthMask(Hi, Lo) << Lo);
    } else if constexpr (K == FieldKind::CountMinus1) {
        return ((w >> Lo) & widthMask(Hi, Lo)) + 1u;
    } else if constexpr (K == FieldKind::Bool) {
        return ((w >> Lo) & 1u) != 0;
    } else {
        return (w >> Lo) & widthMask(Hi, Lo);
    }
}
}  // namespace detail

#define CF_FIELD(name, hi, lo, Kind, Table) detail::FieldType<FieldKind::Kind>::type name{};
#define CF_METHOD(NAME, offset, count, stride, FIELDS)      \
    struct NAME {                                           \
        static constexpr Method kMethod = Method::NAME;     \
        static constexpr uint32_t kOffset = offset;         \
        static constexpr uint32_t kCount = count;           \
        FIELDS                                              \
        constexpr uint32_t pack() const;                    \
        static constexpr NAME unpack(uint32_t word);        \
    };
#include "cmdbuf/methods.inc"
#undef CF_METHOD
#undef CF_FIELD

#define CF_FIELD(name, hi, lo, Kind, Table) w |= detail::pack<FieldKind::Kind, hi, lo>(name);
#define CF_METHOD(NAME, offset, count, stride, FIELDS) \
    constexpr uint32_t NAME::pack() const {             \
        uint32_t w = 0;                                 \
        FIELDS                                          \
        return w;                                       \
    }
#include "cmdbuf/methods.inc"
#undef CF_METHOD
#undef CF_FIELD

#define CF_FIELD(name, hi, lo, Kind, Table) a.name = detail::unpack<FieldKind::Kind, hi, lo>(word);
#define CF_METHOD(NAME, offset, count, stride, FIELDS)   \
    constexpr NAME NAME::unpack(uint32_t word) {          \
        NAME a{};                                         \
        FIELDS                                            \
        return a;                                         \
    }
#include "cmdbuf/methods.inc"
#undef CF_METHOD
#undef CF_FIELD

}  // namespace cmdbuf::args
