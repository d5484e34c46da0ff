// The RSX's counters: one list (counters.inc) and what every counter struct derives from it.
//
// DrawStats (the rasterizer's, per draw), DrawCounters (RsxObserver::onDraw), RsxCounters (and the
// RSX's atomic mirror of it) and the renderer's PassStats each take their fields from the rows
// whose column says so, and get the same arithmetic (counter_struct.inc): `a += b` and `a -= b`
// add and subtract every counter of the struct and leave its other fields alone, so a pass's
// figures are sums of draws or the difference of two snapshots. Adding a counter is one row.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

namespace cf::gpu {

// One count per CELL_GCM_PRIMITIVE_* value (POINTS = 1 … POLYGON = 10; 0 is unused).
using PrimitiveCounts = std::array<uint64_t, 11>;

// counters.inc's Rsx column.
enum class RsxSource : uint8_t { kNone, kSum, kOwn };

struct CounterInfo {
    std::string_view name, key, doc;
    bool draw, observed;
    RsxSource rsx;
    bool pass;
};

// Row selection by a column's value: CF_COUNTER_IF_<value>(tokens) keeps the tokens when the
// value says "in this struct". A value the list does not define is a build error.
#define CF_COUNTER_IF_0(...)
#define CF_COUNTER_IF_1(...) __VA_ARGS__
#define CF_COUNTER_IF_Sum(...) __VA_ARGS__
#define CF_COUNTER_IF_Own(...) __VA_ARGS__
// Rsx column: only the rows RsxCounters sums from each rasterized draw's DrawStats.
#define CF_COUNTER_IF_SUM_0(...)
#define CF_COUNTER_IF_SUM_Sum(...) __VA_ARGS__
#define CF_COUNTER_IF_SUM_Own(...)
#define CF_COUNTER_BOOL_0 false
#define CF_COUNTER_BOOL_1 true
#define CF_COUNTER_RSX_0 ::cf::gpu::RsxSource::kNone
#define CF_COUNTER_RSX_Sum ::cf::gpu::RsxSource::kSum
#define CF_COUNTER_RSX_Own ::cf::gpu::RsxSource::kOwn

// The list as data, for the checks below and for tests that walk every counter.
inline constexpr CounterInfo kCounters[] = {
#define CF_COUNTER(Type, name, key, Draw, Observed, Rsx, Pass, doc)                                 \
    CounterInfo{#name, key, doc, CF_COUNTER_BOOL_##Draw, CF_COUNTER_BOOL_##Observed, CF_COUNTER_RSX_##Rsx, \
                CF_COUNTER_BOOL_##Pass},
#include "gpu_emu/counters.inc"
#undef CF_COUNTER
};

namespace counters_detail {

constexpr bool snakeCase(std::string_view k) {
    if (k.empty() || k.front() == '_' || k.back() == '_') return false;
    for (char c : k)
        if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_')) return false;
    return true;
}

enum class ListProblem : uint8_t {
    kNone, kKeyNotSnakeCase, kNoDoc, kDuplicateKey, kDuplicateName, kSumWithoutDraw, kObservedWithoutDraw, kPassWithoutObserved
};

// The first thing wrong with a list.
constexpr ListProblem listProblem(std::span<const CounterInfo> list) {
    for (size_t i = 0; i < list.size(); ++i) {
        const CounterInfo& c = list[i];
        if (!snakeCase(c.key)) return ListProblem::kKeyNotSnakeCase;
        if (c.doc.empty()) return ListProblem::kNoDoc;
        for (size_t j = i + 1; j < list.size(); ++j) {
            if (list[j].key == c.key) return ListProblem::kDuplicateKey;
            if (list[j].name == c.name) return ListProblem::kDuplicateName;
        }
        // Every figure needs a source: RsxCounters sums only what DrawStats counts, DrawCounters
        // copies DrawStats (the draw's gpuCycles is the timing model's), and PassStats sums
        // DrawCounters (draws is the PassObserver's own count of onDraw calls).
        if (c.rsx == RsxSource::kSum && !c.draw) return ListProblem::kSumWithoutDraw;
        if (c.observed && !c.draw && c.name != "gpuCycles") return ListProblem::kObservedWithoutDraw;
        if (c.pass && !c.observed && c.name != "draws") return ListProblem::kPassWithoutObserved;
    }
    return ListProblem::kNone;
}

// A bad row is a compile error that names the problem: a throw is not a constant expression,
// and the compiler shows the line it stopped at.
constexpr bool checkList(std::span<const CounterInfo> list) {
    switch (listProblem(list)) {
        case ListProblem::kNone: return true;
        case ListProblem::kKeyNotSnakeCase: throw "counters.inc: a JSON key that is not snake_case";
        case ListProblem::kNoDoc: throw "counters.inc: a counter without doc";
        case ListProblem::kDuplicateKey: throw "counters.inc: two counters share one JSON key";
        case ListProblem::kDuplicateName: throw "counters.inc: a counter is listed twice";
        case ListProblem::kSumWithoutDraw: throw "counters.inc: Rsx = Sum needs Draw = 1";
        case ListProblem::kObservedWithoutDraw: throw "counters.inc: Observed = 1 needs Draw = 1";
        case ListProblem::kPassWithoutObserved: throw "counters.inc: Pass = 1 needs Observed = 1";
    }
    return false;
}
static_assert(checkList(kCounters));

}  // namespace counters_detail

// The arithmetic counter_struct.inc gives every struct.
inline void counterAdd(uint64_t& a, uint64_t b) { a += b; }
inline void counterSub(uint64_t& a, uint64_t b) { a -= b; }
template <size_t N>
void counterAdd(std::array<uint64_t, N>& a, const std::array<uint64_t, N>& b) {
    for (size_t i = 0; i < N; ++i) a[i] += b[i];
}
template <size_t N>
void counterSub(std::array<uint64_t, N>& a, const std::array<uint64_t, N>& b) {
    for (size_t i = 0; i < N; ++i) a[i] -= b[i];
}

// The atomic mirror's field type for a counter type (the RSX's threads bump, any thread reads).
template <class T>
struct AtomicCounter {
    using type = std::atomic<T>;
};
template <size_t N>
struct AtomicCounter<std::array<uint64_t, N>> {
    using type = std::array<std::atomic<uint64_t>, N>;
};
template <class T>
using AtomicCounterOf = typename AtomicCounter<T>::type;

inline uint64_t counterLoad(const std::atomic<uint64_t>& a) { return a.load(std::memory_order_relaxed); }
template <size_t N>
std::array<uint64_t, N> counterLoad(const std::array<std::atomic<uint64_t>, N>& a) {
    std::array<uint64_t, N> v{};
    for (size_t i = 0; i < N; ++i) v[i] = a[i].load(std::memory_order_relaxed);
    return v;
}

}  // namespace cf::gpu
