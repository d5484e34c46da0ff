// Command-processor throughput: RSX words consumed per second by the emulated RSX's front end.
//
//   cellframe_rsx_bench [--benchmark_repetitions=5 --benchmark_report_aggregates_only=true]
//
// Each iteration re-executes a 1 MiB FIFO (262144 words) from get = 0 to put = its end and waits
// for idle; items/s are words/s. BM_CopyBaseline copies the same words with memcpy: the speed of
// touching the words at all, the reference the RSX's figures are read against.
#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <memory>
#include <vector>

#include <benchmark/benchmark.h>

#include "cmdbuf/gcm.h"
#include "cmdbuf/writer.h"
#include "gpu_emu/rsx.h"

namespace {

namespace a = cmdbuf::args;
namespace gcm = cmdbuf::gcm;
using cf::gpu::Rsx;
using cf::gpu::RsxConfig;

constexpr size_t kFifoBytes = cf::gpu::kIoPageSize;

double processCpuSeconds() {
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_nsec) * 1e-9;
}

struct Bench {
    explicit Bench(bool backEndThread)
        : rsx([&] {
              RsxConfig c;
              c.localMemoryBytes = size_t{16} << 20;
              c.backEndThread = backEndThread;
              return c;
          }()),
          main(static_cast<uint32_t*>(std::aligned_alloc(4096, kFifoBytes)), &std::free) {
        std::memset(main.get(), 0, kFifoBytes);
        if (!rsx.memory().mapMainMemory(0, main.get(), kFifoBytes).ok()) std::abort();
    }
    cmdbuf::CommandWriter writer() { return cmdbuf::CommandWriter(std::span<uint32_t>(main.get(), kFifoBytes / 4 - 16), 0); }

    void run(benchmark::State& state, size_t words) {
        const double cpu0 = processCpuSeconds();
        for (auto _ : state) {
            rsx.setGetPut(0, static_cast<uint32_t>(words * 4));
            if (rsx.waitIdle(std::chrono::seconds(30)) != cf::gpu::WaitResult::kIdle) {
                state.SkipWithError(rsx.fault() ? rsx.fault()->message.c_str() : "timeout");
                break;
            }
        }
        // CPU time of every thread of the process (front end, back end, this one) per iteration:
        // what an iteration costs, less sensitive than real time to a loaded host.
        state.counters["cpu_ms/iter"] =
            (processCpuSeconds() - cpu0) * 1e3 / static_cast<double>(std::max<int64_t>(1, state.iterations()));
        state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * words));
        state.counters["MB/s"] = benchmark::Counter(static_cast<double>(state.iterations() * words * 4) / 1e6,
                                                    benchmark::Counter::kIsRate);
    }

    Rsx rsx;
    std::unique_ptr<uint32_t, decltype(&std::free)> main;
};

// Single-register packets (header + 1 data word) of plain state methods.
void BM_RegisterWrites(benchmark::State& state) {
    Bench b(true);
    auto w = b.writer();
    uint32_t i = 0;
    while (w.fits(8)) {
        bool ok = w.put(a::NV4097_SET_DEPTH_FUNC{.func = gcm::CompareFunc::LEQUAL}) &&
                  w.put(a::NV4097_SET_BLEND_FUNC_SFACTOR{.rgb = gcm::BlendFactor::ONE, .alpha = gcm::BlendFactor::ONE}) &&
                  w.put(a::NV4097_SET_TEXTURE_OFFSET{.offset = i * 64}, i % 16) &&
                  w.put(a::NV4097_SET_STENCIL_FUNC_REF{.ref = i & 0xFF});
        if (!ok) break;
        ++i;
    }
    b.run(state, w.size());
}
BENCHMARK(BM_RegisterWrites)->UseRealTime()->Unit(benchmark::kMillisecond);

// Long packets: 32-word SET_TRANSFORM_PROGRAM uploads (one header per 32 data words).
void BM_RegisterWritesPacked(benchmark::State& state) {
    Bench b(true);
    auto w = b.writer();
    std::vector<uint32_t> ucode(32, 0x401F9C6C);
    while (w.fits(33) && w.putArray(cmdbuf::Method::NV4097_SET_TRANSFORM_PROGRAM, 0, ucode)) {
    }
    b.run(state, w.size());
}
BENCHMARK(BM_RegisterWritesPacked)->UseRealTime()->Unit(benchmark::kMillisecond);

// A frame-like mix per draw: surface and blend state, two texture units, 4 vec4 constants, one
// vertex array, a draw, a back-end label every 16 draws and an occlusion query every 8.
void realisticMix(benchmark::State& state, bool backEndThread) {
    Bench b(backEndThread);
    auto w = b.writer();
    std::vector<uint32_t> constants(16, 0x3F800000);
    uint32_t draw = 0;
    while (w.fits(160)) {
        bool ok = w.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = true}) &&
                  w.put(a::NV4097_SET_DEPTH_FUNC{.func = gcm::CompareFunc::LEQUAL}) &&
                  w.put(a::NV4097_SET_CULL_FACE_ENABLE{.enable = true}) &&
                  w.put(a::NV4097_SET_BLEND_ENABLE{.enable = draw % 2 == 0}) &&
                  w.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::LOCAL, .offset = 0x1000 * (draw % 8)}) &&
                  w.put(a::NV4097_SET_TRANSFORM_PROGRAM_START{.slot = draw % 4});
        for (uint32_t unit = 0; unit < 2 && ok; ++unit) {
            ok = w.put(a::NV4097_SET_TEXTURE_OFFSET{.offset = 0x100000 + unit * 0x10000}, unit) &&
                 w.put(a::NV4097_SET_TEXTURE_FORMAT{.location = gcm::LocationPlus1::LOCAL, .dimension = 2,
                                                    .format = gcm::TextureFormat::A8R8G8B8, .format_bit7 = true,
                                                    .mipmap = 1}, unit) &&
                 w.put(a::NV4097_SET_TEXTURE_CONTROL0{.enable = true}, unit) &&
                 w.put(a::NV4097_SET_TEXTURE_IMAGE_RECT{.height = 256, .width = 256}, unit);
        }
        ok = ok && gcm::setTransformConstants(w, 4 * (draw % 64), constants) &&
             w.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 3, .stride = 12}, 0) &&
             w.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = 0}, 0);
        if (draw % 8 == 0)
            ok = ok && w.put(a::NV4097_CLEAR_REPORT_VALUE{.type = gcm::ReportType::ZPASS_PIXEL_CNT}) &&
                 w.put(a::NV4097_SET_ZPASS_PIXEL_COUNT_ENABLE{.enable = true});
        ok = ok && w.put(a::NV4097_SET_BEGIN_END{.primitive = gcm::Primitive::TRIANGLES}) &&
             w.put(a::NV4097_DRAW_ARRAYS{.first = 0, .count = 36}) &&
             w.put(a::NV4097_SET_BEGIN_END{.primitive = gcm::Primitive::END});
        if (draw % 8 == 0)
            ok = ok && w.put(a::NV4097_GET_REPORT{.offset = 16 * (draw / 8 % 2048), .type = gcm::ReportType::ZPASS_PIXEL_CNT});
        if (draw % 16 == 15)
            ok = ok && w.put(a::NV4097_SET_SEMAPHORE_OFFSET{.offset = (64 + draw / 16 % 192) * 16}) &&
                 w.put(a::NV4097_BACK_END_WRITE_SEMAPHORE_RELEASE{.value = draw});
        if (!ok) break;
        ++draw;
    }
    b.run(state, w.size());
    state.counters["draws/s"] = benchmark::Counter(static_cast<double>(state.iterations() * draw), benchmark::Counter::kIsRate);
}
void BM_RealisticMix(benchmark::State& state) { realisticMix(state, true); }
void BM_RealisticMixInlineBackEnd(benchmark::State& state) { realisticMix(state, false); }
BENCHMARK(BM_RealisticMix)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RealisticMixInlineBackEnd)->UseRealTime()->Unit(benchmark::kMillisecond);

// Back-end fences: a frame of chained blocks (each block's last word a JUMP to the next, as the
// fence-guarded allocator chains them) of small draws. PerBlock writes a back-end label at the
// start of every block (the fence that frees the block before it); PerFrame writes the same words
// with plain register writes in their place (SET_SEMAPHORE_OFFSET + NO_OPERATION) and one label
// at the end of the frame, which both streams have. The argument is the block size in bytes.
// docs/PERF.md "Back-end fences" compares the two.
void fencedBlocks(benchmark::State& state, bool fencePerBlock) {
    Bench b(true);
    const uint32_t blockWords = static_cast<uint32_t>(state.range(0)) / 4;
    const uint32_t blocks = static_cast<uint32_t>(kFifoBytes / 4 - 16) / blockWords;
    uint32_t* words = b.main.get();
    const std::vector<uint32_t> matrix(16, 0x3F800000);
    uint32_t draws = 0;
    size_t end = 0;
    for (uint32_t blk = 0; blk < blocks; ++blk) {
        const uint32_t base = blk * blockWords;
        cmdbuf::CommandWriter w(std::span<uint32_t>(words + base, blockWords), base * 4);
        const uint32_t label = 64 + blk % 128;
        bool ok = w.put(a::NV4097_SET_SEMAPHORE_OFFSET{.offset = label * 16});
        ok = ok && (fencePerBlock && blk > 0 ? w.put(a::NV4097_BACK_END_WRITE_SEMAPHORE_RELEASE{.value = blk})
                                             : w.put(a::NV4097_NO_OPERATION{.value = 0}));
        const bool last = blk + 1 == blocks;
        const size_t tail = last ? 4 : 1;  // the frame's fence, or the JUMP to the next block
        while (ok && w.fits(32 + tail)) {  // an object: its matrix (4 constants) and a draw
            ok = gcm::setTransformConstants(w, 4 * (draws % 64), matrix) &&
                 w.put(a::NV4097_SET_DEPTH_FUNC{.func = draws % 2 ? gcm::CompareFunc::LEQUAL : gcm::CompareFunc::LESS}) &&
                 w.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 3, .stride = 12}, 0) &&
                 w.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = 0}, 0) &&
                 w.put(a::NV4097_SET_BEGIN_END{.primitive = gcm::Primitive::TRIANGLES}) &&
                 w.put(a::NV4097_DRAW_ARRAYS{.first = 0, .count = 36}) &&
                 w.put(a::NV4097_SET_BEGIN_END{.primitive = gcm::Primitive::END});
            if (ok) ++draws;
        }
        if (ok) ok = w.nop(w.remaining() - tail);
        if (last) {
            ok = ok && w.put(a::NV4097_SET_SEMAPHORE_OFFSET{.offset = 63 * 16}) &&
                 w.put(a::NV4097_BACK_END_WRITE_SEMAPHORE_RELEASE{.value = 1});
            end = base + w.size();
        } else {
            ok = ok && w.jump((base + blockWords) * 4);
        }
        if (!ok) {
            state.SkipWithError("the frame does not fit");
            return;
        }
    }
    b.run(state, end);
    state.counters["draws/s"] = benchmark::Counter(static_cast<double>(state.iterations() * draws), benchmark::Counter::kIsRate);
    state.counters["blocks/s"] = benchmark::Counter(static_cast<double>(state.iterations() * blocks), benchmark::Counter::kIsRate);
    const cf::gpu::RsxCounters c = b.rsx.counters();
    const double frames = static_cast<double>(std::max<int64_t>(1, state.iterations()));
    state.counters["labels/frame"] = static_cast<double>(c.backEndLabelWrites) / frames;
    state.counters["handovers/frame"] = static_cast<double>(c.backEndHandOvers) / frames;
    state.counters["wakeups/frame"] = static_cast<double>(c.backEndWakeups) / frames;
}
void BM_FencePerBlock(benchmark::State& state) { fencedBlocks(state, true); }
void BM_FencePerFrame(benchmark::State& state) { fencedBlocks(state, false); }
BENCHMARK(BM_FencePerBlock)->Arg(512)->Arg(4096)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FencePerFrame)->Arg(512)->Arg(4096)->UseRealTime()->Unit(benchmark::kMillisecond);

// The reference: copying the same 1 MiB of words.
void BM_CopyBaseline(benchmark::State& state) {
    std::vector<uint32_t> src(kFifoBytes / 4, 0x00040384), dst(kFifoBytes / 4);
    for (auto _ : state) {
        std::memcpy(dst.data(), src.data(), kFifoBytes);
        benchmark::DoNotOptimize(dst.data());
        benchmark::ClobberMemory();
    }
    state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * src.size()));
}
BENCHMARK(BM_CopyBaseline)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
