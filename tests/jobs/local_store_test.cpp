// Strict and direct execution: DMA get/put through the 256 KB local store, every MFC rule, and
// byte counting.
#include <algorithm>
#include <array>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <numeric>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "jobs/dma.h"
#include "jobs/spu_pool.h"

namespace cf::jobs {
namespace {

// Main memory the tests DMA from and to: 128-byte aligned, filled with a known pattern.
struct alignas(128) Buffer {
    std::array<std::byte, 64 * 1024> bytes{};
    Buffer() {
        for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<std::byte>(i * 7 + 3);
    }
    std::byte* at(size_t offset) { return bytes.data() + offset; }
};

bool inside(std::span<const std::byte> whole, const void* p) {
    const auto a = reinterpret_cast<uintptr_t>(whole.data());
    const auto x = reinterpret_cast<uintptr_t>(p);
    return x >= a && x < a + whole.size();
}

// Runs one job and returns its error (null when it succeeded).
std::exception_ptr runOne(SpuPool& pool, JobDesc job) {
    DependencyCounter done;
    pool.submit(std::move(job), {.signal = &done});
    return done.waitNoThrow();
}

// The job sums four input elements into one output element. In strict mode it sees local-store
// copies and its output reaches main memory only after it returns; in direct mode it works on
// main memory. The result is the same.
TEST(StrictMode, CopiesInputsInAndOutputsBack) {
    for (ExecMode mode : {ExecMode::kStrict, ExecMode::kDirect}) {
        SCOPED_TRACE(mode == ExecMode::kStrict ? "strict" : "direct");
        SpuPool pool({.spus = 2});
        Buffer in;
        alignas(16) std::array<uint32_t, 256> out{};
        std::atomic<int> checks{0};
        JobDesc job{.name = "sum",
                    .entry = [&](JobContext& ctx) {
                        EXPECT_EQ(ctx.mode(), mode);
                        ASSERT_EQ(ctx.inputCount(), 4u);
                        ASSERT_EQ(ctx.outputCount(), 1u);
                        const bool strict = ctx.mode() == ExecMode::kStrict;
                        for (size_t i = 0; i < 4; ++i) {
                            EXPECT_EQ(inside(ctx.localStore(), ctx.input(i).data()), strict);
                            EXPECT_EQ(ctx.input(i).data() == in.at(i * 4096), !strict);
                        }
                        EXPECT_EQ(inside(ctx.localStore(), ctx.output(0).data()), strict);
                        std::span<uint32_t> o = ctx.outputAs<uint32_t>(0);
                        for (size_t k = 0; k < o.size(); ++k) {
                            uint32_t sum = 0;
                            for (size_t i = 0; i < 4; ++i) sum += ctx.inputAs<uint32_t>(i)[k];
                            o[k] = sum;
                        }
                        // Strict: main memory is untouched until the DMA put after return.
                        if (strict) {
                            EXPECT_EQ(out[0], 0u);
                        }
                        checks.fetch_add(1);
                    },
                    .inputs = {{in.at(0), 4096}, {in.at(4096), 4096}, {in.at(8192), 4096}, {in.at(12288), 4096}},
                    .outputs = {{out.data(), 1024}},
                    .mode = mode};
        ASSERT_FALSE(runOne(pool, job));
        EXPECT_EQ(checks.load(), 1);
        for (size_t k = 0; k < out.size(); ++k) {
            uint32_t expect = 0;
            for (size_t i = 0; i < 4; ++i) {
                uint32_t v;
                std::memcpy(&v, in.at(i * 4096 + k * 4), 4);
                expect += v;
            }
            ASSERT_EQ(out[k], expect) << "word " << k;
        }
        const SpuStats t = pool.stats().total();
        if (mode == ExecMode::kStrict) {
            EXPECT_EQ(t.dmaGetBytes, 4u * 4096u);
            EXPECT_EQ(t.dmaPutBytes, 1024u);
            EXPECT_EQ(t.dmaTransfers, 5u);
        } else {
            EXPECT_EQ(t.dmaGetBytes + t.dmaPutBytes, 0u);
        }
    }
}

TEST(StrictMode, PoolDefaultModeAndPerJobOverride) {
    SpuPool direct({.spus = 1, .defaultMode = ExecMode::kDirect});
    std::atomic<int> strictSeen{0}, directSeen{0};
    auto probe = [&](JobContext& ctx) { (ctx.mode() == ExecMode::kStrict ? strictSeen : directSeen).fetch_add(1); };
    ASSERT_FALSE(runOne(direct, {.entry = probe}));
    ASSERT_FALSE(runOne(direct, {.entry = probe, .mode = ExecMode::kStrict}));
    EXPECT_EQ(strictSeen.load(), 1);
    EXPECT_EQ(directSeen.load(), 1);
    EXPECT_EQ(SpuPool({.spus = 1}).defaultMode(), ExecMode::kStrict);
}

// Transfers of 1, 2, 4 and 8 bytes land at a local-store address with the same low 4 bits.
TEST(StrictMode, SmallTransfersKeepTheirQuadwordOffset) {
    SpuPool pool({.spus = 1});
    Buffer in;
    std::atomic<int> ok{0};
    JobDesc job{.entry = [&](JobContext& ctx) {
                    for (size_t i = 0; i < ctx.inputCount(); ++i) {
                        const auto ls = reinterpret_cast<uintptr_t>(ctx.input(i).data());
                        const auto ea = reinterpret_cast<uintptr_t>(in.at(0)) + (i == 0 ? 1 : i == 1 ? 6 : i == 2 ? 12 : 8);
                        if ((ls & 15) == (ea & 15) && std::memcmp(ctx.input(i).data(), reinterpret_cast<const void*>(ea),
                                                                  ctx.input(i).size()) == 0)
                            ok.fetch_add(1);
                    }
                },
                .inputs = {{in.at(1), 1}, {in.at(6), 2}, {in.at(12), 4}, {in.at(8), 8}}};
    ASSERT_FALSE(runOne(pool, job));
    EXPECT_EQ(ok.load(), 4);
}

TEST(StrictMode, FullLocalStoreFits) {
    SpuPool pool({.spus = 1});
    Buffer in;
    std::atomic<size_t> scratch{0};
    // 16 KB code + 4 x 16 KB input + 16 KB output + scratch + 16 KB stack = exactly 256 KB.
    static std::array<std::byte, 16384> sink alignas(16);
    JobDesc job{.entry = [&](JobContext& ctx) {
                    scratch = ctx.scratch().size();
                    EXPECT_TRUE(inside(ctx.localStore(), ctx.scratch().data()));
                    EXPECT_TRUE(inside(ctx.localStore(), ctx.scratch().data() + ctx.scratch().size() - 1));
                },
                .inputs = {{in.at(0), 16384}, {in.at(16384), 16384}, {in.at(32768), 16384}, {in.at(49152), 16384}},
                .outputs = {{sink.data(), 16384}},
                .localStore = {.code = 16384, .scratch = kLocalStoreBytes - 16384 * 7, .stack = 16384}};
    EXPECT_FALSE(runOne(pool, job));
    EXPECT_EQ(scratch.load(), kLocalStoreBytes - 16384u * 7u);
}

// Every rule: the job fails with a DmaError naming it, its entry point is not called and nothing
// is written back.
struct Violation {
    const char* label;
    DmaRule rule;
    JobDesc (*make)(Buffer& in, Buffer& out);
};

const Violation kViolations[] = {
    {"misaligned", DmaRule::kAlignment,
     [](Buffer& in, Buffer&) { return JobDesc{.inputs = {{in.at(8), 32}}}; }},
    {"small_misaligned", DmaRule::kAlignment,
     [](Buffer& in, Buffer&) { return JobDesc{.inputs = {{in.at(2), 4}}}; }},
    {"output_misaligned", DmaRule::kAlignment,
     [](Buffer&, Buffer& out) { return JobDesc{.outputs = {{out.at(4), 64}}}; }},
    {"odd_size", DmaRule::kSize, [](Buffer& in, Buffer&) { return JobDesc{.inputs = {{in.at(0), 24}}}; }},
    {"over_16k", DmaRule::kTransferSize,
     [](Buffer& in, Buffer&) { return JobDesc{.inputs = {{in.at(0), kDmaMaxTransferBytes + 16}}}; }},
    {"list_too_long", DmaRule::kListLength,
     [](Buffer& in, Buffer&) {
         JobDesc j;
         for (uint32_t i = 0; i <= kDmaMaxListElements; ++i) j.inputs.push_back({in.at(16 * (i % 64)), 16});
         return j;
     }},
    {"over_256k", DmaRule::kLocalStoreBudget,
     [](Buffer& in, Buffer&) {
         return JobDesc{.inputs = {{in.at(0), 16384}, {in.at(16384), 16384}, {in.at(32768), 16384}, {in.at(49152), 16384}},
                        .localStore = {.scratch = 200 * 1024}};
     }},
    {"input_buffer_small", DmaRule::kBufferSize,
     [](Buffer& in, Buffer&) {
         return JobDesc{.inputs = {{in.at(0), 32}, {in.at(64), 32}}, .localStore = {.input = 48}};
     }},
    {"null_address", DmaRule::kAddress, [](Buffer&, Buffer&) { return JobDesc{.inputs = {{nullptr, 16}}}; }},
};

class DmaRuleTest : public ::testing::TestWithParam<Violation> {};

TEST_P(DmaRuleTest, ViolationFailsTheJobNamingTheRule) {
    SpuPool pool({.spus = 1});
    Buffer in, out;
    const Buffer pristine;
    std::atomic<int> entered{0};
    JobDesc job = GetParam().make(in, out);
    job.name = "cull 7";
    job.entry = [&](JobContext& ctx) {
        entered.fetch_add(1);
        for (size_t i = 0; i < ctx.outputCount(); ++i) std::fill(ctx.output(i).begin(), ctx.output(i).end(), std::byte{0});
    };
    const std::exception_ptr e = runOne(pool, job);
    ASSERT_TRUE(e) << "the job should fail";
    try {
        std::rethrow_exception(e);
    } catch (const DmaError& d) {
        EXPECT_EQ(d.rule(), GetParam().rule);
        const std::string what = d.what();
        EXPECT_NE(what.find("DMA rule '" + std::string(dmaRuleName(GetParam().rule)) + "'"), std::string::npos) << what;
        EXPECT_NE(what.find("cull 7"), std::string::npos) << what;
    } catch (...) {
        FAIL() << "expected a DmaError";
    }
    EXPECT_EQ(entered.load(), 0);
    EXPECT_EQ(std::memcmp(out.bytes.data(), pristine.bytes.data(), out.bytes.size()), 0) << "nothing is written back";
    EXPECT_EQ(pool.stats().total().jobsFailed, 1u);

    // The same descriptor in direct mode is not checked (where it is safe to run).
    if (GetParam().rule != DmaRule::kAddress) {
        job.mode = ExecMode::kDirect;
        EXPECT_FALSE(runOne(pool, job));
        EXPECT_EQ(entered.load(), 1);
    }
}

INSTANTIATE_TEST_SUITE_P(EveryRule, DmaRuleTest, ::testing::ValuesIn(kViolations),
                         [](const ::testing::TestParamInfo<Violation>& p) { return std::string(p.param.label); });

TEST(StrictMode, RuleNamesAreDistinct) {
    const DmaRule all[] = {DmaRule::kSize,   DmaRule::kAlignment,        DmaRule::kTransferSize,
                           DmaRule::kListLength, DmaRule::kLocalStoreBudget, DmaRule::kBufferSize,
                           DmaRule::kLocalStoreRange, DmaRule::kAddress};
    std::vector<std::string> names;
    for (DmaRule r : all) names.emplace_back(dmaRuleName(r));
    std::sort(names.begin(), names.end());
    EXPECT_EQ(std::unique(names.begin(), names.end()), names.end());
}

// Explicit transfers during the job: checked against the rules in strict mode, counted in both.
TEST(StrictMode, ExplicitDmaInsideTheJob) {
    SpuPool pool({.spus = 1});
    Buffer in, out;
    JobDesc good{.name = "stream",
                 .entry = [&](JobContext& ctx) {
                     std::span<std::byte> s = ctx.scratch();
                     ctx.dmaGet(s.data(), in.at(4096), 2048);
                     ctx.dmaPut(out.at(0), s.data(), 2048);
                     EXPECT_EQ(ctx.dmaBytes(), 4096u);
                 },
                 .localStore = {.scratch = 4096}};
    ASSERT_FALSE(runOne(pool, good));
    EXPECT_EQ(std::memcmp(out.at(0), in.at(4096), 2048), 0);
    EXPECT_EQ(pool.stats().total().dmaGetBytes, 2048u);
    EXPECT_EQ(pool.stats().total().dmaPutBytes, 2048u);

    struct Bad {
        const char* label;
        DmaRule rule;
        void (*act)(JobContext&, Buffer&);
    };
    const Bad bad[] = {
        {"outside local store", DmaRule::kLocalStoreRange,
         [](JobContext& ctx, Buffer& b) {
             alignas(16) std::byte onStack[64];
             ctx.dmaGet(onStack, b.at(0), 64);
         }},
        {"over 16 KB", DmaRule::kTransferSize,
         [](JobContext& ctx, Buffer& b) { ctx.dmaGet(ctx.scratch().data(), b.at(0), 32768); }},
        {"misaligned local", DmaRule::kAlignment,
         [](JobContext& ctx, Buffer& b) { ctx.dmaPut(b.at(0), ctx.scratch().data() + 4, 64); }},
    };
    for (const Bad& c : bad) {
        SCOPED_TRACE(c.label);
        const std::exception_ptr e = runOne(pool, {.name = "stream", .entry = [&c, &in](JobContext& ctx) { c.act(ctx, in); },
                                                   .localStore = {.scratch = 40000}});
        ASSERT_TRUE(e);
        try {
            std::rethrow_exception(e);
        } catch (const DmaError& d) {
            EXPECT_EQ(d.rule(), c.rule) << d.what();
        }
    }
}

// A job that throws after writing its local-store output writes nothing back.
TEST(StrictMode, FailedJobWritesNothingBack) {
    SpuPool pool({.spus = 1});
    Buffer out;
    const Buffer pristine;
    const std::exception_ptr e = runOne(pool, {.entry = [](JobContext& ctx) {
                                                   std::fill(ctx.output(0).begin(), ctx.output(0).end(), std::byte{0xEE});
                                                   throw std::runtime_error("late failure");
                                               },
                                               .outputs = {{out.at(0), 4096}}});
    ASSERT_TRUE(e);
    EXPECT_EQ(std::memcmp(out.bytes.data(), pristine.bytes.data(), out.bytes.size()), 0);
}

TEST(DmaRules, CheckTransferDirectly) {
    alignas(16) static std::byte mem[64];
    EXPECT_TRUE(dmaTransferValid(mem, 0, 16));
    EXPECT_TRUE(dmaTransferValid(mem + 4, 4, 4));
    EXPECT_FALSE(dmaTransferValid(mem + 4, 8, 4));  // low 4 bits differ
    EXPECT_TRUE(dmaTransferValid(nullptr, 0, 0));   // an empty transfer moves nothing
    EXPECT_THROW(checkDmaTransfer(mem, 0, 48 + 1, "x"), DmaError);
    EXPECT_NO_THROW(checkDmaTransfer(mem, 0, kDmaMaxTransferBytes, "x"));
}

}  // namespace
}  // namespace cf::jobs
