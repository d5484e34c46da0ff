// The counter list (gpu_emu/counters.inc) and the structs derived from it: every row of a struct's
// column is a field that += adds and -= subtracts, and nothing else is touched.
#include <gtest/gtest.h>

#include <initializer_list>
#include <string_view>

#include "gpu_emu/counters.h"
#include "gpu_emu/rsx.h"
#include "rasterizer.h"

using namespace cf::gpu;

namespace {

size_t rowOf(std::string_view key) {
    for (size_t i = 0; i < std::size(kCounters); ++i)
        if (kCounters[i].key == key) return i;
    ADD_FAILURE() << "no row with key " << key;
    return 0;
}

// Each row gets its own value, so a field added into another one shows.
uint64_t value(std::string_view key, uint64_t seed) { return seed * 1000003 + rowOf(key) * 7919 + 1; }
void set(uint64_t& f, uint64_t v) { f = v; }
void set(PrimitiveCounts& f, uint64_t v) {
    for (size_t i = 0; i < f.size(); ++i) f[i] = v + i;
}
uint64_t plus(uint64_t a, uint64_t b) { return a + b; }
PrimitiveCounts plus(PrimitiveCounts a, const PrimitiveCounts& b) {
    for (size_t i = 0; i < a.size(); ++i) a[i] += b[i];
    return a;
}

DrawStats filledDrawStats(uint64_t seed) {
    DrawStats s;
#define CF_COUNTER(Type, name, key, Draw, Observed, Rsx, Pass, doc) CF_COUNTER_IF_##Draw(set(s.name, value(key, seed));)
#include "gpu_emu/counters.inc"
#undef CF_COUNTER
    return s;
}
DrawCounters filledDrawCounters(uint64_t seed) {
    DrawCounters s;
#define CF_COUNTER(Type, name, key, Draw, Observed, Rsx, Pass, doc) CF_COUNTER_IF_##Observed(set(s.name, value(key, seed));)
#include "gpu_emu/counters.inc"
#undef CF_COUNTER
    return s;
}
RsxCounters filledRsxCounters(uint64_t seed) {
    RsxCounters s;
#define CF_COUNTER(Type, name, key, Draw, Observed, Rsx, Pass, doc) CF_COUNTER_IF_##Rsx(set(s.name, value(key, seed));)
#include "gpu_emu/counters.inc"
#undef CF_COUNTER
    return s;
}

// How many visits zipCounters makes: one per row of the struct's column.
template <class S>
size_t zipped() {
    S s;
    size_t n = 0;
    s.zipCounters(S{}, [&](auto&, const auto&) { ++n; });
    return n;
}

}  // namespace

TEST(CounterList, KeysAndNamesAreUniqueAndEveryRowIsInSomeStruct) {
    for (size_t i = 0; i < std::size(kCounters); ++i) {
        const CounterInfo& c = kCounters[i];
        EXPECT_TRUE(c.draw || c.observed || c.rsx != RsxSource::kNone || c.pass) << c.name << " is in no struct";
        for (size_t j = i + 1; j < std::size(kCounters); ++j) {
            EXPECT_NE(c.key, kCounters[j].key);
            EXPECT_NE(c.name, kCounters[j].name);
        }
    }
}

// The checks counters.h runs on the list at compile time find each kind of bad row.
TEST(CounterList, BadRowsAreFound) {
    using counters_detail::ListProblem;
    using counters_detail::listProblem;
    constexpr CounterInfo ok{"samplesTested", "samples_tested", "doc", true, true, RsxSource::kSum, true};
    constexpr CounterInfo good[] = {ok, {"ropWrites", "rop_writes", "doc", true, true, RsxSource::kSum, true}};
    static_assert(listProblem(good) == ListProblem::kNone);
    EXPECT_EQ(listProblem(kCounters), ListProblem::kNone);
    auto problem = [](std::initializer_list<CounterInfo> l) { return listProblem(std::span<const CounterInfo>(l.begin(), l.size())); };
    EXPECT_EQ(problem({ok, {"ropWrites", "samples_tested", "doc", true, true, RsxSource::kSum, true}}), ListProblem::kDuplicateKey);
    EXPECT_EQ(problem({ok, {"samplesTested", "samples_tested2", "doc", true, true, RsxSource::kSum, true}}),
              ListProblem::kDuplicateName);
    EXPECT_EQ(problem({{"ropWrites", "ropWrites", "doc", true, true, RsxSource::kSum, true}}), ListProblem::kKeyNotSnakeCase);
    EXPECT_EQ(problem({{"ropWrites", "rop_writes", "", true, true, RsxSource::kSum, true}}), ListProblem::kNoDoc);
    EXPECT_EQ(problem({{"ropWrites", "rop_writes", "doc", false, false, RsxSource::kSum, false}}), ListProblem::kSumWithoutDraw);
    EXPECT_EQ(problem({{"ropWrites", "rop_writes", "doc", false, true, RsxSource::kOwn, false}}), ListProblem::kObservedWithoutDraw);
    EXPECT_EQ(problem({{"ropWrites", "rop_writes", "doc", true, false, RsxSource::kSum, true}}), ListProblem::kPassWithoutObserved);
}

TEST(CounterList, EachStructHasItsColumnsRows) {
    size_t draw = 0, observed = 0, rsx = 0;
    for (const CounterInfo& c : kCounters) draw += c.draw, observed += c.observed, rsx += c.rsx != RsxSource::kNone;
    EXPECT_EQ(zipped<DrawStats>(), draw);
    EXPECT_EQ(zipped<DrawCounters>(), observed);
    EXPECT_EQ(zipped<RsxCounters>(), rsx);
}

TEST(CounterList, AddAndDiffCoverEveryCounter) {
    {
        const DrawStats a = filledDrawStats(1), b = filledDrawStats(2), c = a + b;
#define CF_COUNTER(Type, name, key, Draw, Observed, Rsx, Pass, doc) \
    CF_COUNTER_IF_##Draw(EXPECT_EQ(c.name, plus(a.name, b.name)) << "DrawStats::" #name;)
#include "gpu_emu/counters.inc"
#undef CF_COUNTER
        EXPECT_EQ(c - b, a);
        EXPECT_EQ(a - a, DrawStats{});
        DrawStats d = a;
        d += b;
        d -= a;
        EXPECT_EQ(d, b);
    }
    {
        DrawCounters a = filledDrawCounters(3), b = filledDrawCounters(4);
        a.sequence = 17, a.primitive = 5, b.sequence = 18, b.primitive = 4;
        const DrawCounters c = a + b;
#define CF_COUNTER(Type, name, key, Draw, Observed, Rsx, Pass, doc) \
    CF_COUNTER_IF_##Observed(EXPECT_EQ(c.name, plus(a.name, b.name)) << "DrawCounters::" #name;)
#include "gpu_emu/counters.inc"
#undef CF_COUNTER
        EXPECT_EQ(c.sequence, 17u);  // not a counter: the left operand's
        EXPECT_EQ(c.primitive, 5u);
        EXPECT_EQ(c - b, a);
    }
    {
        const RsxCounters a = filledRsxCounters(5), b = filledRsxCounters(6), c = a + b;
#define CF_COUNTER(Type, name, key, Draw, Observed, Rsx, Pass, doc) \
    CF_COUNTER_IF_##Rsx(EXPECT_EQ(c.name, plus(a.name, b.name)) << "RsxCounters::" #name;)
#include "gpu_emu/counters.inc"
#undef CF_COUNTER
        EXPECT_EQ(c - b, a);
        EXPECT_EQ(a - a, RsxCounters{});
    }
}
