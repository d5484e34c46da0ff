// Film grain, the last LDR pass (docs/RENDERER.md "Post chain: film grain on the SPUs"), on the RSX
// (a fragment program) or, as the PS3 did its SPU post effects, on the SPUs:
//
//   RSX   NV3089 copy: the LDR surface (local) → the main-memory image (IO-mapped, MEMORY_HOST_BUFFER)
//         back-end label kGrainCopied = ticket          (after the copy has landed)
//         SEMAPHORE_ACQUIRE kGrainDone == ticket         (the front end stalls here)
//   SPUs  a gate job waits for kGrainCopied == ticket, then runs the tile jobs as a job list; per
//         tile: DMA its rows into local store, grain::apply, DMA them back; the last tile to
//         finish writes kGrainDone = ticket
//   RSX   NV3089 copy: the main-memory image → the next LDR surface (local)
//
// Why it cannot deadlock, for any SPU count (1 included), allocator and timing: the gate job is
// the runner's `afterLists` job (display/runner.h), parked until every display-list job of the
// frame has finished. From then on every list the RSX executes up to the acquire is in memory,
// linked and closed: the RSX reaches the copy and its label without any SPU, so the gate, waiting
// for the label, waits for something that needs nothing it holds. The tiles, queued only after
// the copy, need only their own DMA (the gate runs them itself if it is the only SPU), and the
// last writes kGrainDone, which is all the acquire waits for. Lists still start in slot order
// and the RSX still executes slots in order, and no list job waits for a handoff job. Had the job
// waiting for the copy been queued with the lists instead, it could take the only SPU while a list
// before the grain's slot was still unwritten: the RSX would stop at that slot and the job would
// wait for a copy the RSX never reaches — the deadlock this order rules out. A handshake that does
// not complete (a tile job failing a DMA rule, the RSX faulting or ending the frame without the
// copy) ends with an error: the gate gives up when the RSX faults, goes idle without the copy or
// the watchdog passes, a tile's error fails the gate, and the runner stops the RSX when the gate
// failed.
#include <algorithm>
#include <chrono>
#include <cstring>
#include <stdexcept>
#include <thread>

#include "jobs/counter.h"
#include "jobs/spu_pool.h"
#include "passes/commands.h"

#include "grain.h"
#include "programs.h"

namespace cf::render {

namespace a = cmdbuf::args;

namespace {

uint64_t nowNs() {
    return static_cast<uint64_t>(
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count());
}

// A 1:1 NV3089 copy of a W × H A8R8G8B8 image (ZOH, s = destination x exactly).
bool copyImage(cmdbuf::CommandWriter& c, uint32_t srcDma, uint32_t srcOffset, uint32_t srcPitch, uint32_t dstDma, uint32_t dstOffset,
               uint32_t dstPitch, uint32_t W, uint32_t H) {
    return c.put(a::NV3089_SET_CONTEXT_DMA_IMAGE{.handle = srcDma}) &&
           c.put(a::NV3089_SET_CONTEXT_SURFACE{.handle = gcm::ContextSurface::SURFACE2D}) &&
           c.put(a::NV3062_SET_CONTEXT_DMA_IMAGE_DESTIN{.handle = dstDma}) &&
           c.put(a::NV3062_SET_COLOR_FORMAT{.format = gcm::Surface2dFormat::A8R8G8B8}) &&
           c.put(a::NV3062_SET_PITCH{.source = srcPitch, .destin = dstPitch}) && c.put(a::NV3062_SET_OFFSET_DESTIN{.offset = dstOffset}) &&
           c.put(a::NV3089_SET_COLOR_CONVERSION{.conversion = gcm::TransferConversion::TRUNCATE}) &&
           c.put(a::NV3089_SET_COLOR_FORMAT{.format = gcm::TransferScaleFormat::A8R8G8B8}) &&
           c.put(a::NV3089_SET_OPERATION{.operation = gcm::TransferOperation::SRCCOPY}) && c.put(a::NV3089_CLIP_POINT{.x = 0, .y = 0}) &&
           c.put(a::NV3089_CLIP_SIZE{.width = W, .height = H}) && c.put(a::NV3089_IMAGE_OUT_POINT{.x = 0, .y = 0}) &&
           c.put(a::NV3089_IMAGE_OUT_SIZE{.width = W, .height = H}) && c.put(a::NV3089_DS_DX{.ratio = 1u << 20}) &&
           c.put(a::NV3089_DT_DY{.ratio = 1u << 20}) && c.put(a::NV3089_IMAGE_IN_SIZE{.width = W, .height = H}) &&
           c.put(a::NV3089_IMAGE_IN_FORMAT{.pitch = srcPitch, .origin = gcm::TransferOrigin::CORNER,
                                           .interpolator = gcm::TransferInterpolator::ZOH}) &&
           c.put(a::NV3089_IMAGE_IN_OFFSET{.offset = srcOffset}) && c.put(a::NV3089_IMAGE_IN{.x = 0, .y = 0});
}

// The gate job: waits for the RSX's copy — its back-end label, written once the copy has landed
// in main memory — then hands the tiles to the SPUs and helps run them. The jobs start once the
// lists are written, usually long before the RSX gets there: one SPU waits, not six, and its poll
// backs off to 1 ms sleeps, so the wait takes no host time from the RSX's rasterizer (at most 1 ms
// of latency on a pass the RSX waits for anyway). Gives up when the RSX faults or the watchdog
// passes.
void grainGate(jobs::JobContext& ctx, GrainHandoff& h) {
    const uint64_t t0 = nowNs();
    gpu::RsxMemory& mem = h.rsx->memory();
    constexpr uint32_t kCopied = display::labels::kGrainCopied;
    auto sleep = std::chrono::microseconds(20);
    for (uint32_t n = 0; mem.readLabel(kCopied) != h.ticket; ++n) {
        if (h.rsx->fault())
            throw std::runtime_error("grain: the RSX faulted before its copy (label " + std::to_string(kCopied) + ") reached ticket " +
                                     std::to_string(h.ticket));
        // Idle with every list written: it ended the frame without the copy (the grain's list
        // failed), and the label will not come. (The label lands before the RSX can go idle.)
        if (h.rsx->idle() && mem.readLabel(kCopied) != h.ticket)
            throw std::runtime_error("grain: the RSX finished the frame without its copy (label " + std::to_string(kCopied) +
                                     " never reached ticket " + std::to_string(h.ticket) + ")");
        if (nowNs() - t0 > uint64_t{h.watchdogMs} * 1'000'000)
            throw std::runtime_error("grain: label " + std::to_string(kCopied) + " (the RSX's copy to main memory) never reached ticket " +
                                     std::to_string(h.ticket) + " (it holds " + std::to_string(mem.readLabel(kCopied)) + ") within " +
                                     std::to_string(h.watchdogMs) + " ms");
        if (n < 64) {
            std::this_thread::yield();
        } else {
            std::this_thread::sleep_for(sleep);
            sleep = std::min(sleep * 2, std::chrono::microseconds(1000));
        }
    }
    const uint64_t t1 = nowNs();
    h.waitNs.store(t1 - t0, std::memory_order_relaxed);
    if (h.trace && h.trace->enabled()) {
        const uint64_t origin = nowNs() - h.trace->nowNs();
        h.trace->complete("grain: wait for label " + std::to_string(kCopied), "spu", t0 - origin, t1 - t0,
                          {{"ticket", static_cast<int64_t>(h.ticket)}});
    }
    // The tiles as one job list; waiting on their counter runs them on this SPU too, and rethrows
    // the first tile's error (a DMA rule), which fails this job and so the frame.
    jobs::DependencyCounter tiles;
    ctx.pool().submitList(h.tileJobs, {.signal = &tiles});
    tiles.wait();
}

// One tile job: rows [tile · rowsPerTile, …) of the main-memory image, in strict mode.
void grainTile(jobs::JobContext& ctx, GrainHandoff& h, uint32_t tile) {
    const uint64_t t0 = nowNs();
    gpu::RsxMemory& mem = h.rsx->memory();
    const uint32_t y0 = tile * h.rowsPerTile;
    const uint32_t rows = std::min(h.rowsPerTile, h.height - y0);
    const uint32_t rowBytes = (h.width * 4 + 15) & ~15u;  // whole quadwords; the pitch holds them
    // The rows in, as a DMA list would bring them: one element per row (≤ 16 KB each, ≤ 2048
    // elements), into the scratch area of the local store, processed in place, put back.
    std::span<std::byte> ls = ctx.scratch();
    CHECK(ls.size() >= size_t{rows} * rowBytes);
    for (uint32_t r = 0; r < rows; ++r) ctx.dmaGet(ls.data() + size_t{r} * rowBytes, h.host + size_t{y0 + r} * h.pitch, rowBytes);
    for (uint32_t r = 0; r < rows; ++r) {
        std::byte* row = ls.data() + size_t{r} * rowBytes;
        for (uint32_t x = 0; x < h.width; ++x) {
            uint32_t texel;
            std::memcpy(&texel, row + size_t{x} * 4, 4);
            texel = grain::apply(texel, h.key, h.strength, x, y0 + r);
            std::memcpy(row + size_t{x} * 4, &texel, 4);
        }
    }
    for (uint32_t r = 0; r < rows; ++r) ctx.dmaPut(h.host + size_t{y0 + r} * h.pitch, ls.data() + size_t{r} * rowBytes, rowBytes);
    h.spuNs.fetch_add(nowNs() - t0, std::memory_order_relaxed);
    h.dmaBytes.fetch_add(ctx.dmaBytes(), std::memory_order_relaxed);
    // The last tile releases the RSX: every put before it is complete (the DMA is synchronous
    // here; an SPU would fence its puts), and the release store publishes them with the label.
    if (h.remaining.fetch_sub(1, std::memory_order_acq_rel) == 1) {
        mem.writeLabel(display::labels::kGrainDone, h.ticket);
        if (h.trace && h.trace->enabled())
            h.trace->instant("grain: SPUs release label " + std::to_string(display::labels::kGrainDone), "spu", h.trace->nowNs(),
                             {{"ticket", static_cast<int64_t>(h.ticket)}});
    }
}

}  // namespace

Status writeGrainRsx(alloc::SubListWriter& w, const PassContext& ctx, uint32_t source, uint32_t target, uint32_t key) {
    const RenderOptions& opt = ctx.opt;
    const FrameResources& res = ctx.res;
    const Layout& L = res.layout;
    const uint32_t W = opt.width, H = opt.height;
    const uint32_t desc[10] = {kFpGrain, 2,
                               f2u(static_cast<float>(key & 0xFFFFu)), f2u(static_cast<float>(key >> 16)),
                               f2u(static_cast<float>(grain::strengthSteps(opt.grainStrength))), 0,
                               f2u(1.0f / static_cast<float>(W)), f2u(1.0f / static_cast<float>(H)), 0, 0};
    const gcm::TextureDesc image = textureDesc(GpuTexture{source, W, H, 1}, false, gcm::TextureWrap::CLAMP_TO_EDGE);
    constexpr uint32_t kStateWords = 8 * gcm::kPutWords;
    const uint32_t consumer =
        static_cast<uint32_t>(gcm::kSetRenderTargetWords + kStateWords + gcm::kBindTexture2DWords + kFullScreenTriangleWords);
    return w.embed(desc, consumer, [&](cmdbuf::CommandWriter& c, uint32_t io) {
        return gcm::setRenderTarget(c, {.target = gcm::SurfaceTarget::TARGET_0, .colorOffset = {target}, .colorPitch = {W * 4},
                                        .zetaOffset = L.zeta, .zetaPitch = W * 4, .width = W, .height = H}) &&
               c.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = false}) && c.put(a::NV4097_SET_DEPTH_MASK{.enable = false}) &&
               c.put(a::NV4097_SET_CULL_FACE_ENABLE{.enable = false}) && c.put(a::NV4097_SET_BLEND_ENABLE{.enable = false}) &&
               c.put(a::NV4097_SET_STENCIL_TEST_ENABLE{.enable = false}) && c.put(a::NV4097_SET_DEPTH_BOUNDS_TEST_ENABLE{.enable = false}) &&
               c.put(a::NV4097_SET_COLOR_MASK{.b = true, .g = true, .r = true, .a = true}) &&
               c.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::MAIN, .offset = io}) &&
               gcm::bindTexture2D(c, 0, image) && fullScreenTriangle(c, res.fullScreenVb);
    });
}

Status writeGrainSpu(alloc::SubListWriter& w, const PassContext& ctx, uint32_t source, uint32_t target, uint32_t ticket) {
    const RenderOptions& opt = ctx.opt;
    const FrameResources& res = ctx.res;
    const uint32_t W = opt.width, H = opt.height;
    CHECK(res.grainHost != nullptr);
    namespace labels = display::labels;
    namespace ContextDma = gcm::ContextDma;
    cmdbuf::CommandWriter& c = w.writer();
    const bool ok =
        copyImage(c, ContextDma::MEMORY_FRAME_BUFFER, source, W * 4, ContextDma::MEMORY_HOST_BUFFER, res.grainIo, res.grainPitch, W, H) &&
        gcm::writeBackEndLabel(c, labels::kGrainCopied * gpu::kLabelStride, gpu::backEndSemaphoreValue(ticket)) &&
        c.put(a::NV406E_SEMAPHORE_OFFSET{labels::kGrainDone * gpu::kLabelStride}) && c.put(a::NV406E_SEMAPHORE_ACQUIRE{ticket}) &&
        copyImage(c, ContextDma::MEMORY_HOST_BUFFER, res.grainIo, res.grainPitch, ContextDma::MEMORY_FRAME_BUFFER, target, W * 4, W, H);
    return w.result(ok);
}

uint32_t grainRowsPerTile(uint32_t pitch) {
    uint32_t rows = 32;
    while (rows > 1 && size_t{rows} * pitch > (size_t{128} << 10)) rows /= 2;
    return rows;
}

std::vector<jobs::JobDesc> grainTileJobs(GrainHandoff& h) {
    h.remaining.store(h.tiles, std::memory_order_relaxed);
    h.spuNs.store(0, std::memory_order_relaxed);
    h.waitNs.store(0, std::memory_order_relaxed);
    h.dmaBytes.store(0, std::memory_order_relaxed);
    const uint32_t rowBytes = (h.width * 4 + 15) & ~15u;
    GrainHandoff* hp = &h;
    if (h.tileJobs.size() != h.tiles) {  // the same every frame: built once
        h.tileJobs.clear();
        for (uint32_t t = 0; t < h.tiles; ++t)
            h.tileJobs.push_back({.name = "grain tile " + std::to_string(t),
                                  .entry = [hp, t](jobs::JobContext& c) { grainTile(c, *hp, t); },
                                  .localStore = {.scratch = h.rowsPerTile * rowBytes},
                                  .mode = jobs::ExecMode::kStrict});
    }
    return {{.name = "grain: wait for the RSX's copy", .entry = [hp](jobs::JobContext& c) { grainGate(c, *hp); }, .mode = jobs::ExecMode::kStrict}};
}

}  // namespace cf::render
