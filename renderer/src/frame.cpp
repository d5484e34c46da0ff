#include "renderer/frame.h"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <mutex>
#include <numeric>

#include <glm/gtc/matrix_transform.hpp>
#include <nlohmann/json.hpp>

#include "cmdbuf/args.h"
#include "common/check.h"
#include "display/labels.h"
#include "display/runner.h"
#include "gpu_emu/rsx.h"
#include "frame_resources.h"
#include "frame_view.h"
#include "programs.h"

namespace cf::render {

namespace {

namespace a = cmdbuf::args;
namespace gcm = cmdbuf::gcm;
using cmdbuf::Method;

// A back-end label written at the end of each pass: the RSX's own record of when a pass ended
// (the observer turns it into per-pass times and counters). The label map owns its number.
constexpr uint32_t kPassLabel = display::labels::kPassEnd;
using display::ListJob;

uint64_t nowNs() {
    return static_cast<uint64_t>(
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count());
}

uint64_t fnv1a(const void* data, size_t bytes, uint64_t h = 0xCBF29CE484222325ull) {
    const auto* p = static_cast<const uint8_t*>(data);
    for (size_t i = 0; i < bytes; ++i) h = (h ^ p[i]) * 0x100000001B3ull;
    return h;
}

uint32_t f2u(float f) { return std::bit_cast<uint32_t>(f); }

// Command words of the writers whose programs read embedded data (the data's consumer must fit in
// its chunk, SubListWriter::embedData): a full-screen triangle, and a light's volume passes (the
// volumes' commands, plus a full-screen triangle pair in the reference mode).
constexpr uint32_t kFullScreenTriangleWords = 24;
constexpr uint32_t kLightVolumeWords = 400;
constexpr uint32_t kLightCommandWords = kLightVolumeWords + 2 * kFullScreenTriangleWords + 8;
static_assert(kLightCommandWords + 2 * (2 + 64) + 2 + 1 + 2 * 4 <= kMinBlockBytes / 4,
              "the smallest block must hold a light's two descriptors and its commands");

enum Pass : uint32_t { kPassSetup, kPassGeometry, kPassSky, kPassLights, kPassResolve, kPassToneMap, kPassCount };
const char* const kPassNames[kPassCount] = {"setup", "geometry", "sky", "lights", "resolve", "tonemap"};

// Light i's occlusion query lands in report entry kFirstLightReport + i (local report area).
constexpr uint32_t kFirstLightReport = 16;
constexpr uint32_t kMaxLights = gpu::kReportCount - kFirstLightReport;

// How a light is drawn (docs/RENDERER.md "Lights").
enum class LightMode : uint8_t { kCulled, kStencil, kDepthBoundsOnly, kInside, kFullScreen };

// Per-pass figures from the RSX: draws' counters and the pass-end labels, in back-end order.
class PassObserver final : public gpu::RsxObserver {
public:
    void attach(gpu::Rsx* rsx) { m_rsx = rsx; }
    void begin() {
        std::lock_guard lk(m_mutex);
        m_passes.assign(kPassCount, PassStats{});
        for (uint32_t i = 0; i < kPassCount; ++i) m_passes[i].name = kPassNames[i];
        m_current = 0;
        m_lastNs = nowNs();
        m_lastGpuNs = m_rsx ? m_rsx->gpuTimeNs() : 0;
        m_ends.assign(kPassCount, {0, 0});
        m_frameStartNs = m_lastNs;
    }
    void onDraw(const gpu::DrawCounters& c) override {
        std::lock_guard lk(m_mutex);
        if (m_current >= m_passes.size()) return;
        PassStats& p = m_passes[m_current];
        ++p.draws;
        p.vertices += c.vertices;
        p.trianglesSetUp += c.trianglesSetUp;
        p.trianglesCulled += c.trianglesCulled;
        p.trianglesClipped += c.trianglesClipped;
        p.samplesTested += c.samplesTested;
        p.fragmentsShaded += c.fragmentsShaded;
        p.textureTaps += c.textureTaps;
        p.ropWrites += c.ropWrites;
        p.rejectedDepthBounds += c.rejectedDepthBounds;
        p.rejectedStencil += c.rejectedStencil;
        p.rejectedDepth += c.rejectedDepth;
        p.rejectedKill += c.rejectedKill;
    }
    void onLabelWrite(uint32_t index, uint32_t value, gpu::LabelWriter writer) override {
        if (index != kPassLabel || writer != gpu::LabelWriter::kBackEnd) return;
        const uint64_t t = nowNs();
        const uint64_t g = m_rsx ? m_rsx->gpuTimeNs() : 0;
        std::lock_guard lk(m_mutex);
        if (value >= m_passes.size()) return;
        m_passes[value].hostMs = static_cast<double>(t - m_lastNs) / 1e6;
        m_passes[value].estRsxMs = static_cast<double>(g - m_lastGpuNs) / 1e6;
        m_ends[value] = {m_lastNs, t};
        m_lastNs = t;
        m_lastGpuNs = g;
        m_current = value + 1;
    }
    std::vector<PassStats> passes() const {
        std::lock_guard lk(m_mutex);
        return m_passes;
    }
    std::vector<std::pair<uint64_t, uint64_t>> spans() const {
        std::lock_guard lk(m_mutex);
        return m_ends;
    }

private:
    mutable std::mutex m_mutex;
    gpu::Rsx* m_rsx = nullptr;
    std::vector<PassStats> m_passes;
    std::vector<std::pair<uint64_t, uint64_t>> m_ends;
    size_t m_current = 0;
    uint64_t m_lastNs = 0, m_lastGpuNs = 0, m_frameStartNs = 0;
};

// Writes `floats` (a multiple of 4) into transform constants from `slot`: SET_TRANSFORM_CONSTANT
// takes 8 vec4 per packet after a LOAD.
bool putConstants(cmdbuf::CommandWriter& w, uint32_t slot, std::span<const float> floats) {
    bool ok = true;
    for (size_t at = 0; at < floats.size() && ok; at += 32) {
        const size_t n = std::min<size_t>(32, floats.size() - at);
        uint32_t words[32];
        for (size_t i = 0; i < n; ++i) words[i] = f2u(floats[at + i]);
        ok = w.put(a::NV4097_SET_TRANSFORM_CONSTANT_LOAD{static_cast<uint32_t>(slot + at / 4)}) &&
             w.putArray(Method::NV4097_SET_TRANSFORM_CONSTANT, 0, std::span<const uint32_t>(words, n));
    }
    return ok;
}
uint32_t constantWords(size_t floats) { return static_cast<uint32_t>((floats + 31) / 32 * 2 + floats + (floats + 31) / 32); }

void pushRows(std::vector<float>& out, const glm::mat4& m, int rows = 4) {
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < 4; ++c) out.push_back(m[c][r]);  // glm is column-major
}
void pushRows3(std::vector<float>& out, const glm::mat3& m) {
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) out.push_back(m[c][r]);
        out.push_back(0.0f);
    }
}

}  // namespace

class FrameRenderer::Impl {
public:
    Impl(const Scene& s, const RenderOptions& o) : scene(s), opt(o) {}

    Status init();
    Result<FrameResult> render(uint64_t frame, const Camera& camera, bool readImages);

    // Display-list writers.
    Status writeSetup(alloc::SubListWriter& w);
    Status writeGeometry(alloc::SubListWriter& w, std::span<const uint32_t> objects, const FrameView& fv, double t, double tPrev,
                         std::atomic<uint64_t>& visible, std::atomic<uint64_t>& triangles);
    Status writeSky(alloc::SubListWriter& w);
    Status writePost(alloc::SubListWriter& w);
    // A light's passes, split so a shadow map job can sit between its query and its shading.
    enum class LightPart : uint8_t { kWhole, kBeforeShade, kShade };
    struct LightPlan {
        LightMode mode = LightMode::kCulled;
        float radius = 0, angular = 0;
        glm::vec3 viewCentre{0};
        float shadowStrength = 0;  // > 0: the shadowed program and a shadow map
        glm::mat4 shadowViewProj{1};
    };
    bool shadowCandidate(uint32_t index) const { return render::shadowCandidate(scene, opt, index); }
    LightPlan planLight(uint32_t index, const FrameView& lv) const;
    Status writeLight(alloc::SubListWriter& w, uint32_t index, const FrameView& lv, LightPart part);
    Status writeShadowMap(alloc::SubListWriter& w, uint32_t index, const FrameView& lv, double t, uint64_t& casters);
    Status surfaceGBuffer(cmdbuf::CommandWriter& w) const;
    Status passEnd(alloc::SubListWriter& w, Pass p) const;
    bool bindTexture(cmdbuf::CommandWriter& w, uint32_t unit, const GpuTexture& t, bool linearFilter, uint32_t wrap,
                     uint32_t format = gcm::TextureFormat::A8R8G8B8) const;
    bool bindGBuffer(cmdbuf::CommandWriter& w) const;
    Status fullScreenTriangle(alloc::SubListWriter& w);

    void readImages(FrameImages& out, uint64_t& gbufferHash);

    const Scene& scene;
    RenderOptions opt;
    gpu::ProgramRegistry programs;
    PassObserver observer;
    std::unique_ptr<display::DisplayRunner> runner;
    FrameResources res;
    size_t peakCommandMemory = 0;
};

Status FrameRenderer::Impl::init() {
    if (opt.width < 8 || opt.height < 8 || opt.width > 4096 || opt.height > 4096)
        return Error{"bad image size", "--size", std::to_string(opt.width) + "x" + std::to_string(opt.height) +
                                                     " is outside 8x8 … 4096x4096", ExitCode::kUsage};
    if (opt.msaa != 1 && opt.msaa != 2 && opt.msaa != 4)
        return Error{"bad MSAA mode", "--msaa", std::to_string(opt.msaa) + " is not 1, 2 or 4", ExitCode::kUsage};
    if (opt.spus < 1 || opt.spus > 6) return Error{"bad SPU count", "--spus", std::to_string(opt.spus) + " is not 1 … 6", ExitCode::kUsage};
    if (opt.geometryJobs < 1 || opt.geometryJobs > 256)
        return Error{"bad job count", "geometry jobs", std::to_string(opt.geometryJobs) + " is not 1 … 256", ExitCode::kUsage};
    if (opt.allocator == alloc::StrategyKind::kFencedBlocks && (opt.blockCount < 2 || opt.blockCount > display::labels::kMaxBlocks))
        return Error{"bad block count", "--blocks", std::to_string(opt.blockCount) + " is not 2 … " + std::to_string(display::labels::kMaxBlocks),
                     ExitCode::kUsage};
    // A block must hold the frame's largest command group: a light's program descriptors with the
    // volume passes that read them (kLightCommandWords and the descriptors: under 3 KiB).
    if (opt.blockBytes < kMinBlockBytes || opt.blockBytes > (1u << 20) || opt.blockBytes % 16 != 0)
        return Error{"bad block size", "--block-size",
                     std::to_string(opt.blockBytes) + " is not a multiple of 16 in " + std::to_string(kMinBlockBytes) +
                         " … 1048576 bytes (a block must hold a light's descriptors and volume passes)",
                     ExitCode::kUsage};
    if (opt.inject != alloc::Injection::kNone && opt.allocator != alloc::StrategyKind::kFencedBlocks)
        return Error{"bad option", "--inject", "the injections are bugs of the fenced blocks: use --allocator blocks", ExitCode::kUsage};
    registerPrograms(programs);

    // Local memory: the G-buffer (super-sampled), resolve and LDR targets, then the scene.
    const Layout layout = surfaceLayout(opt);
    const uint64_t need = localMemoryNeed(layout, scene);
    if (scene.lights.size() > kMaxLights)
        return Error{"too many lights", scene.source, std::to_string(scene.lights.size()) + " lights (at most " + std::to_string(kMaxLights) + ")"};
    const size_t localBytes = std::max<size_t>(size_t{64} << 20, (need + (size_t{16} << 20)) & ~((size_t{1} << 20) - 1));
    if (localBytes > (size_t{1} << 30))
        return Error{"the scene does not fit the RSX's memory", scene.source,
                     std::to_string(need >> 20) + " MiB of surfaces, textures and geometry (at most 1 GiB)"};

    display::RunnerConfig dc;
    dc.spus = opt.spus;
    dc.alloc.kind = opt.allocator;
    dc.alloc.blockBytes = opt.blockBytes;
    dc.alloc.blockCount = opt.blockCount;
    dc.alloc.poison = opt.checkReuse;
    dc.alloc.inject = opt.inject;
    dc.alloc.injectEvery = opt.injectEvery;
    dc.checkReuse = opt.checkReuse;
    dc.noise = opt.noise;
    dc.localMemoryBytes = localBytes;
    dc.rasterThreads = opt.rasterThreads;
    dc.watchdogMs = opt.watchdogMs;
    dc.programs = &programs;
    dc.observer = &observer;
    dc.trace = opt.trace;
    runner = std::make_unique<display::DisplayRunner>(dc);
    observer.attach(&runner->rsx());
    res = uploadResources(runner->rsx().memory(), scene, opt, layout, localBytes);
    return {};
}

Status FrameRenderer::Impl::surfaceGBuffer(cmdbuf::CommandWriter& w) const {
    const Layout& L = res.layout;
    const uint32_t aa = opt.msaa == 4 ? gcm::SurfaceAntialias::SQUARE_CENTERED_4
                      : opt.msaa == 2 ? gcm::SurfaceAntialias::DIAGONAL_CENTERED_2 : gcm::SurfaceAntialias::CENTER_1;
    const float scale[4] = {opt.width / 2.0f, -(opt.height / 2.0f), 0.5f, 0.0f};
    const float offset[4] = {opt.width / 2.0f, opt.height / 2.0f, 0.5f, 0.0f};
    uint32_t sw[4], ow[4];
    for (int i = 0; i < 4; ++i) sw[i] = f2u(scale[i]), ow[i] = f2u(offset[i]);
    const bool ok =
        w.put(a::NV4097_SET_SURFACE_FORMAT{.color = gcm::SurfaceColorFormat::A8R8G8B8, .depth = gcm::SurfaceDepthFormat::Z24S8,
                                           .type = gcm::SurfaceType::PITCH, .antialias = aa}) &&
        w.put(a::NV4097_SET_SURFACE_COLOR_TARGET{.target = gcm::SurfaceTarget::TARGET_MRT3}) &&
        w.put(a::NV4097_SET_SURFACE_COLOR_AOFFSET{.offset = L.rt[0]}) && w.put(a::NV4097_SET_SURFACE_PITCH_A{.pitch = L.colorPitch}) &&
        w.put(a::NV4097_SET_SURFACE_COLOR_BOFFSET{.offset = L.rt[1]}) && w.put(a::NV4097_SET_SURFACE_PITCH_B{.pitch = L.colorPitch}) &&
        w.put(a::NV4097_SET_SURFACE_COLOR_COFFSET{.offset = L.rt[2]}) && w.put(a::NV4097_SET_SURFACE_PITCH_C{.pitch = L.colorPitch}) &&
        w.put(a::NV4097_SET_SURFACE_COLOR_DOFFSET{.offset = L.rt[3]}) && w.put(a::NV4097_SET_SURFACE_PITCH_D{.pitch = L.colorPitch}) &&
        w.put(a::NV4097_SET_SURFACE_ZETA_OFFSET{.offset = L.zeta}) && w.put(a::NV4097_SET_SURFACE_PITCH_Z{.pitch = L.zetaPitch}) &&
        w.put(a::NV4097_SET_SURFACE_CLIP_HORIZONTAL{.x = 0, .width = opt.width}) &&
        w.put(a::NV4097_SET_SURFACE_CLIP_VERTICAL{.y = 0, .height = opt.height}) &&
        w.put(a::NV4097_SET_SCISSOR_HORIZONTAL{.x = 0, .width = opt.width}) &&
        w.put(a::NV4097_SET_SCISSOR_VERTICAL{.y = 0, .height = opt.height}) &&
        w.putArray(Method::NV4097_SET_VIEWPORT_SCALE, 0, sw) && w.putArray(Method::NV4097_SET_VIEWPORT_OFFSET, 0, ow);
    CHECK(ok);
    return {};
}

Status FrameRenderer::Impl::passEnd(alloc::SubListWriter& w, Pass p) const {
    if (Status s = w.ensure(4); !s) return s;
    CHECK(w.writer().put(a::NV4097_SET_SEMAPHORE_OFFSET{.offset = kPassLabel * gpu::kLabelStride}) &&
          w.writer().put(a::NV4097_BACK_END_WRITE_SEMAPHORE_RELEASE{.value = gpu::backEndSemaphoreValue(p)}));
    return {};
}

Status FrameRenderer::Impl::writeSetup(alloc::SubListWriter& w) {
    if (Status s = w.ensure(80); !s) return s;
    cmdbuf::CommandWriter& c = w.writer();
    if (Status s = surfaceGBuffer(c); !s) return s;
    // Clear colour, depth (far) and stencil of the whole G-buffer.
    CHECK(c.put(a::NV4097_SET_COLOR_MASK{.b = true, .g = true, .r = true, .a = true}) &&
          c.put(a::NV4097_SET_COLOR_MASK_MRT{.mrt1_a = true, .mrt1_r = true, .mrt1_g = true, .mrt1_b = true,
                                             .mrt2_a = true, .mrt2_r = true, .mrt2_g = true, .mrt2_b = true,
                                             .mrt3_a = true, .mrt3_r = true, .mrt3_g = true, .mrt3_b = true}) &&
          c.put(a::NV4097_SET_COLOR_CLEAR_VALUE::unpack(0)) &&
          c.put(a::NV4097_SET_ZSTENCIL_CLEAR_VALUE{.stencil = 0, .depth = 0xFFFFFF}) &&
          c.put(a::NV4097_SET_STENCIL_MASK{.mask = 0xFF}) && c.putRaw(Method::NV4097_CLEAR_SURFACE, 0, 0xF3) &&
          c.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = true}) &&
          c.put(a::NV4097_SET_DEPTH_FUNC{.func = gcm::CompareFunc::LESS}) && c.put(a::NV4097_SET_DEPTH_MASK{.enable = true}) &&
          c.put(a::NV4097_SET_STENCIL_TEST_ENABLE{.enable = false}) &&
          c.put(a::NV4097_SET_DEPTH_BOUNDS_TEST_ENABLE{.enable = false}) &&
          c.put(a::NV4097_SET_RENDER_ENABLE{.mode = gcm::RenderEnableMode::always, .report = 0}) &&
          c.put(a::NV4097_SET_BLEND_ENABLE{.enable = false}) &&
          c.put(a::NV4097_SET_CULL_FACE{.face = gcm::CullFace::BACK}) &&
          c.put(a::NV4097_SET_FRONT_FACE{.face = gcm::FrontFace::CCW}));
    return passEnd(w, kPassSetup);
}

bool FrameRenderer::Impl::bindTexture(cmdbuf::CommandWriter& w, uint32_t unit, const GpuTexture& t, bool linearFilter,
                                      uint32_t wrap, uint32_t format) const {
    return w.put(a::NV4097_SET_TEXTURE_OFFSET{.offset = t.offset}, unit) &&
           w.put(a::NV4097_SET_TEXTURE_FORMAT{.location = gcm::LocationPlus1::LOCAL, .dimension = 2,
                                              .format = format, .linear = true, .format_bit7 = true,
                                              .mipmap = t.levels}, unit) &&
           w.put(a::NV4097_SET_TEXTURE_ADDRESS{.wrap_s = wrap, .wrap_t = wrap, .wrap_r = wrap}, unit) &&
           w.put(a::NV4097_SET_TEXTURE_CONTROL0{.max_lod = 12 * 256, .enable = true}, unit) &&
           w.put(a::NV4097_SET_TEXTURE_FILTER{.min = linearFilter ? gcm::TextureMinFilter::LINEAR_NEAREST : gcm::TextureMinFilter::NEAREST,
                                              .mag = linearFilter ? gcm::TextureMagFilter::LINEAR : gcm::TextureMagFilter::NEAREST}, unit) &&
           w.put(a::NV4097_SET_TEXTURE_IMAGE_RECT{.height = t.height, .width = t.width}, unit) &&
           w.put(a::NV4097_SET_TEXTURE_CONTROL3{.pitch = t.width * 4, .depth = 1}, unit);
}

// DRAW_INDEX_ARRAY words (256 indices each) for `indexCount` indices of the bound index array,
// in non-increasing packets that fit the block (chaining when it fills), then END.
static Status drawIndexedAndEnd(alloc::SubListWriter& w, uint32_t indexCount) {
    uint32_t first = 0;
    std::vector<uint32_t> words;
    for (uint32_t left = (indexCount + 255) / 256; left > 0;) {
        const uint32_t room = static_cast<uint32_t>(std::max<size_t>(w.writer().remaining(), 3) - 3);
        const uint32_t n = std::min<uint32_t>({left, room, 2047});
        if (n == 0) {
            if (Status s = w.ensure(64); !s) return s;
            continue;
        }
        words.clear();
        for (uint32_t i = 0; i < n; ++i) {
            const uint32_t count = std::min<uint32_t>(256, indexCount - first);
            words.push_back(a::NV4097_DRAW_INDEX_ARRAY{.first = first, .count = count}.pack());
            first += count;
        }
        CHECK(w.writer().putNonIncreasing(Method::NV4097_DRAW_INDEX_ARRAY, 0, words));
        left -= n;
    }
    if (Status s = w.ensure(2); !s) return s;
    CHECK(w.writer().put(a::NV4097_SET_BEGIN_END{.primitive = gcm::Primitive::END}));
    return {};
}

// An indexed TRIANGLES draw with its fragment program `desc` embedded in the chunk of the
// commands that read it (docs/ALLOCATOR.md "Root cause"): the object's state (`stateWords` words
// from `writeState`), SET_SHADER_PROGRAM, BEGIN, the DRAW_INDEX_ARRAY words, END. A draw too long
// for one chunk is split into several draws of consecutive index ranges, each with its own copy of
// the descriptor; the triangles and their order are the same, so is the image.
template <typename WriteState>
static Status drawIndexedWithProgram(alloc::SubListWriter& w, std::span<const uint32_t> desc, uint32_t indexCount,
                                     uint32_t stateWords, const WriteState& writeState) {
    const uint32_t chunkWords = w.lastChunk().words;
    // What one chunk leaves for the draw words: the tail, the prologue, the data and its JUMP,
    // SET_SHADER_PROGRAM + BEGIN + END, a packet header per 2047 words.
    const int64_t room = int64_t{chunkWords} - 1 - 2 * alloc::CommandAllocator::kSyncWords - static_cast<int64_t>(desc.size()) - 1 - 6;
    auto piece = [](int64_t budget) { return budget > 2 ? static_cast<uint32_t>(budget - (budget + 2047) / 2048) : 1u; };
    uint32_t first = 0;
    std::vector<uint32_t> words;
    bool withState = true;
    for (uint32_t left = (indexCount + 255) / 256; left > 0 || withState;) {
        const uint32_t prefix = withState ? stateWords : 0;
        const uint32_t n = std::min(left, piece(room - prefix));
        const uint32_t drawWords = n + (n + 2046) / 2047;
        const uint32_t consumer = prefix + 6 + drawWords;
        auto io = w.embedData(desc, consumer);
        if (!io) return io.error();
        if (Status s = w.ensure(consumer); !s) return s;  // reserved with the data: never chains here
        cmdbuf::CommandWriter& c = w.writer();
        if (withState) CHECK(writeState(c));
        withState = false;
        CHECK(c.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::MAIN, .offset = *io}) &&
              c.put(a::NV4097_SET_BEGIN_END{.primitive = gcm::Primitive::TRIANGLES}));
        for (uint32_t done = 0; done < n;) {
            const uint32_t k = std::min<uint32_t>(n - done, 2047);
            words.clear();
            for (uint32_t i = 0; i < k; ++i) {
                const uint32_t count = std::min<uint32_t>(256, indexCount - first);
                words.push_back(a::NV4097_DRAW_INDEX_ARRAY{.first = first, .count = count}.pack());
                first += count;
            }
            CHECK(c.putNonIncreasing(Method::NV4097_DRAW_INDEX_ARRAY, 0, words));
            done += k;
        }
        CHECK(c.put(a::NV4097_SET_BEGIN_END{.primitive = gcm::Primitive::END}));
        left -= n;
    }
    return {};
}

// The G-buffer as the light programs read it: unit 0 depth (raw, no compare), 1–3 RT1–RT3, all
// super-sampled, nearest.
bool FrameRenderer::Impl::bindGBuffer(cmdbuf::CommandWriter& w) const {
    const Layout& L = res.layout;
    const uint32_t tw = opt.width * L.sx, th = opt.height * L.sy;
    bool ok = bindTexture(w, 0, GpuTexture{L.zeta, tw, th, 1}, false, gcm::TextureWrap::CLAMP_TO_EDGE, gcm::TextureFormat::DEPTH24_D8);
    for (uint32_t i = 1; i < 4; ++i) ok = ok && bindTexture(w, i, GpuTexture{L.rt[i], tw, th, 1}, false, gcm::TextureWrap::CLAMP_TO_EDGE);
    return ok;
}

Status FrameRenderer::Impl::writeGeometry(alloc::SubListWriter& w, std::span<const uint32_t> objects, const FrameView& fv,
                                          double t, double tPrev, std::atomic<uint64_t>& visibleCount,
                                          std::atomic<uint64_t>& triangleCount) {
    // Every job sets the state it relies on: jobs run in any order, and the RSX state a job's
    // list starts with is whatever the previous slot's list left.
    if (Status s = w.ensure(80); !s) return s;
    if (Status s = surfaceGBuffer(w.writer()); !s) return s;
    CHECK(w.writer().put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = true}) &&
          w.writer().put(a::NV4097_SET_DEPTH_FUNC{.func = gcm::CompareFunc::LESS}) &&
          w.writer().put(a::NV4097_SET_DEPTH_MASK{.enable = true}) &&
          w.writer().put(a::NV4097_SET_BLEND_ENABLE{.enable = false}));
    int lastAlbedo = -2, lastNormal = -2, lastCull = -1;
    std::vector<float> consts;
    consts.reserve(kDynamicConstants * 4);
    uint64_t visible = 0, triangles = 0;
    for (uint32_t oi : objects) {
        const Object& o = scene.objects[oi];
        const Mesh& mesh = scene.meshes[static_cast<size_t>(o.mesh)];
        const GpuMesh& gm = res.meshes[static_cast<size_t>(o.mesh)];
        if (gm.indexCount == 0) continue;
        const glm::mat4 world = scene.objectWorld(oi, t);
        if (!fv.frustum.visible(mesh.bounds.transformed(world))) continue;  // visibility culling on the SPU
        ++visible;
        triangles += gm.indexCount / 3;
        const glm::mat4 prevWorld = scene.objectWorld(oi, tPrev);
        const Material& mat = scene.materials[static_cast<size_t>(mesh.material)];

        consts.clear();
        pushRows(consts, fv.viewProj * world);
        pushRows(consts, fv.prevViewProj * prevWorld);
        pushRows3(consts, glm::transpose(glm::inverse(glm::mat3(fv.view * world))));
        const bool dynamic = o.dynamic;
        if (dynamic) {
            for (const glm::vec3& c : o.sh) consts.insert(consts.end(), {c.x, c.y, c.z, 0.0f});
            pushRows3(consts, glm::transpose(glm::inverse(glm::mat3(world))));
            consts.insert(consts.end(), {o.sunVisibility, 0.0f, 0.0f, 0.0f});
        }
        const float fp[kGBufferFpConstants * 4] = {
            mat.albedo.x, mat.albedo.y, mat.albedo.z, mat.alpha,
            mat.emissive.x, mat.emissive.y, mat.emissive.z, mat.alphaCutoff,
            std::clamp(std::log2(std::max(mat.specPower, 1.0f)) / kSpecPowerLog2Range, 0.0f, 1.0f), std::clamp(mat.specIntensity, 0.0f, 1.0f), mat.albedoTexture >= 0 ? 1.0f : 0.0f, mat.normalTexture >= 0 && !mesh.tangents.empty() ? 1.0f : 0.0f,
            scene.ambient.x, scene.ambient.y, scene.ambient.z, mat.normalScale,
            opt.width / 2.0f, opt.height / 2.0f, 0.0f, 0.0f};
        uint32_t desc[2 + kGBufferFpConstants * 4];
        desc[0] = mat.alphaMask ? kFpGBufferMasked : kFpGBuffer;
        desc[1] = kGBufferFpConstants;
        for (size_t i = 0; i < std::size(fp); ++i) desc[2 + i] = f2u(fp[i]);
        const uint32_t stateWords = constantWords(consts.size()) + 5 * 4 + 2 * 16 + 16 + 12;
        // The object's state, then its program and draw (drawIndexedWithProgram places the
        // program's descriptor in the chunk of the commands that read it).
        auto writeState = [&](cmdbuf::CommandWriter& c) {
            bool ok = c.put(a::NV4097_SET_TRANSFORM_PROGRAM_START{dynamic ? kVpGeometryDynamic : kVpGeometryStatic}) &&
                      putConstants(c, 0, consts);
            const uint32_t vb = gm.vertices;
            ok = ok && c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 3, .stride = kMeshVertexStride}, kAttrPosition) &&
                 c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = vb}, kAttrPosition) &&
                 c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 3, .stride = kMeshVertexStride}, kAttrNormal) &&
                 c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = vb + 12}, kAttrNormal) &&
                 c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 2, .stride = kMeshVertexStride}, kAttrUv) &&
                 c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = vb + 24}, kAttrUv) &&
                 c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 4, .stride = kMeshVertexStride}, kAttrTangent) &&
                 c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = vb + 32}, kAttrTangent);
            if (!dynamic && res.baked[oi])
                ok = ok && c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 4, .stride = 16}, kAttrBaked) &&
                     c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = res.baked[oi]}, kAttrBaked);
            else
                ok = ok && c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 0, .stride = 0}, kAttrBaked);
            if (mat.albedoTexture != lastAlbedo && mat.albedoTexture >= 0) {
                ok = ok && bindTexture(c, 0, res.textures[static_cast<size_t>(mat.albedoTexture)], true, gcm::TextureWrap::WRAP);
            }
            lastAlbedo = mat.albedoTexture;
            if (mat.normalTexture != lastNormal && mat.normalTexture >= 0) {
                ok = ok && bindTexture(c, 1, res.textures[static_cast<size_t>(mat.normalTexture)], true, gcm::TextureWrap::WRAP);
            }
            lastNormal = mat.normalTexture;
            const int cull = mat.doubleSided ? 0 : 1;
            if (cull != lastCull) ok = ok && c.put(a::NV4097_SET_CULL_FACE_ENABLE{.enable = cull == 1});
            lastCull = cull;
            ok = ok && c.put(a::NV4097_SET_INDEX_ARRAY_ADDRESS{.offset = gm.indices}) &&
                 c.put(a::NV4097_SET_INDEX_ARRAY_DMA{.location = gcm::Location::LOCAL, .type = gcm::IndexType::U32});
            return ok;
        };
        if (Status s = drawIndexedWithProgram(w, desc, gm.indexCount, stateWords, writeState); !s) return s;
    }
    visibleCount.fetch_add(visible, std::memory_order_relaxed);
    triangleCount.fetch_add(triangles, std::memory_order_relaxed);
    return {};
}

Status FrameRenderer::Impl::fullScreenTriangle(alloc::SubListWriter& w) {
    if (Status s = w.ensure(kFullScreenTriangleWords); !s) return s;
    cmdbuf::CommandWriter& c = w.writer();
    CHECK(c.put(a::NV4097_SET_TRANSFORM_PROGRAM_START{kVpFullScreen}) &&
          c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 3, .stride = 12}, 0));
    for (uint32_t i = 1; i <= kAttrBaked; ++i)
        CHECK(c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 0, .stride = 0}, i));
    CHECK(c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = res.fullScreenVb}, 0) &&
          c.put(a::NV4097_SET_BEGIN_END{.primitive = gcm::Primitive::TRIANGLES}) &&
          c.put(a::NV4097_DRAW_ARRAYS{.first = 0, .count = 3}) &&
          c.put(a::NV4097_SET_BEGIN_END{.primitive = gcm::Primitive::END}));
    return {};
}

Status FrameRenderer::Impl::writeSky(alloc::SubListWriter& w) {
    // A full-screen triangle at the far plane, depth LEQUAL without writes: only pixels no
    // geometry covered pass.
    const uint32_t desc[6] = {kFpSky, 1, f2u(scene.skyColor.x), f2u(scene.skyColor.y), f2u(scene.skyColor.z), 0};
    auto io = w.embedData(desc, 24 + kFullScreenTriangleWords);
    if (!io) return io.error();
    if (Status s = w.ensure(24); !s) return s;
    cmdbuf::CommandWriter& c = w.writer();
    CHECK(c.put(a::NV4097_SET_DEPTH_FUNC{.func = gcm::CompareFunc::LEQUAL}) && c.put(a::NV4097_SET_DEPTH_MASK{.enable = false}) &&
          c.put(a::NV4097_SET_CULL_FACE_ENABLE{.enable = false}) &&
          c.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::MAIN, .offset = *io}));
    if (Status s = fullScreenTriangle(w); !s) return s;
    return passEnd(w, kPassSky);
}

Status FrameRenderer::Impl::writePost(alloc::SubListWriter& w) {
    const Layout& L = res.layout;
    const uint32_t W = opt.width, H = opt.height;
    // Resolve RT0: the NV3089 scaled blit averages the samples of each pixel (box filter).
    if (Status s = w.ensure(64); !s) return s;
    cmdbuf::CommandWriter& c = w.writer();
    CHECK(c.put(a::NV3089_SET_CONTEXT_DMA_IMAGE{.handle = gcm::ContextDma::MEMORY_FRAME_BUFFER}) &&
          c.put(a::NV3089_SET_CONTEXT_SURFACE{.handle = gcm::ContextSurface::SURFACE2D}) &&
          c.put(a::NV3062_SET_CONTEXT_DMA_IMAGE_DESTIN{.handle = gcm::ContextDma::MEMORY_FRAME_BUFFER}) &&
          c.put(a::NV3062_SET_COLOR_FORMAT{.format = gcm::Surface2dFormat::A8R8G8B8}) &&
          c.put(a::NV3062_SET_PITCH{.source = L.colorPitch, .destin = W * 4}) &&
          c.put(a::NV3062_SET_OFFSET_DESTIN{.offset = L.resolved}) &&
          c.put(a::NV3089_SET_COLOR_FORMAT{.format = gcm::TransferScaleFormat::A8R8G8B8}) &&
          c.put(a::NV3089_SET_OPERATION{.operation = gcm::TransferOperation::SRCCOPY}) &&
          c.put(a::NV3089_CLIP_POINT{.x = 0, .y = 0}) && c.put(a::NV3089_CLIP_SIZE{.width = W, .height = H}) &&
          c.put(a::NV3089_IMAGE_OUT_POINT{.x = 0, .y = 0}) && c.put(a::NV3089_IMAGE_OUT_SIZE{.width = W, .height = H}) &&
          c.put(a::NV3089_DS_DX{.ratio = L.sx << 20}) && c.put(a::NV3089_DT_DY{.ratio = L.sy << 20}) &&
          c.put(a::NV3089_IMAGE_IN_SIZE{.width = W * L.sx, .height = H * L.sy}) &&
          c.put(a::NV3089_IMAGE_IN_FORMAT{.pitch = L.colorPitch, .origin = gcm::TransferOrigin::CORNER,
                                          .interpolator = gcm::TransferInterpolator::FOH}) &&
          c.put(a::NV3089_IMAGE_IN_OFFSET{.offset = L.rt[0]}) && c.put(a::NV3089_IMAGE_IN{.x = 0, .y = 0}));
    if (Status s = passEnd(w, kPassResolve); !s) return s;

    // Tone map into the LDR target: one sample per pixel, no depth.
    const uint32_t desc[6] = {kFpToneMap, 1, f2u(opt.exposure), 0, 0, 0};
    auto io = w.embedData(desc, 80 + kFullScreenTriangleWords + 8);
    if (!io) return io.error();
    if (Status s = w.ensure(80); !s) return s;
    const float scale[4] = {W / 2.0f, -(H / 2.0f), 0.5f, 0.0f};
    const float offset[4] = {W / 2.0f, H / 2.0f, 0.5f, 0.0f};
    uint32_t sw[4], ow[4];
    for (int i = 0; i < 4; ++i) sw[i] = f2u(scale[i]), ow[i] = f2u(offset[i]);
    CHECK(c.put(a::NV4097_SET_SURFACE_FORMAT{.color = gcm::SurfaceColorFormat::A8R8G8B8, .depth = gcm::SurfaceDepthFormat::Z24S8,
                                             .type = gcm::SurfaceType::PITCH, .antialias = gcm::SurfaceAntialias::CENTER_1}) &&
          c.put(a::NV4097_SET_SURFACE_COLOR_TARGET{.target = gcm::SurfaceTarget::TARGET_0}) &&
          c.put(a::NV4097_SET_SURFACE_COLOR_AOFFSET{.offset = L.ldr}) && c.put(a::NV4097_SET_SURFACE_PITCH_A{.pitch = W * 4}) &&
          c.put(a::NV4097_SET_SURFACE_ZETA_OFFSET{.offset = L.zeta}) && c.put(a::NV4097_SET_SURFACE_PITCH_Z{.pitch = W * 4}) &&
          c.put(a::NV4097_SET_SURFACE_CLIP_HORIZONTAL{.x = 0, .width = W}) &&
          c.put(a::NV4097_SET_SURFACE_CLIP_VERTICAL{.y = 0, .height = H}) &&
          c.putArray(Method::NV4097_SET_VIEWPORT_SCALE, 0, sw) && c.putArray(Method::NV4097_SET_VIEWPORT_OFFSET, 0, ow) &&
          c.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = false}) && c.put(a::NV4097_SET_DEPTH_MASK{.enable = false}) &&
          c.put(a::NV4097_SET_CULL_FACE_ENABLE{.enable = false}) && c.put(a::NV4097_SET_BLEND_ENABLE{.enable = false}) &&
          c.put(a::NV4097_SET_STENCIL_TEST_ENABLE{.enable = false}) &&
          c.put(a::NV4097_SET_DEPTH_BOUNDS_TEST_ENABLE{.enable = false}) &&
          c.put(a::NV4097_SET_COLOR_MASK{.b = true, .g = true, .r = true, .a = true}) &&
          c.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::MAIN, .offset = *io}));
    if (opt.quincunx && opt.msaa == 2) {
        // Killzone 2's resolve: the tone map reads the 2× accumulation through the texture unit's
        // quincunx convolution (frame.exr keeps the box resolve above).
        CHECK(bindTexture(c, 0, GpuTexture{L.rt[0], W * 2, H, 1}, false, gcm::TextureWrap::CLAMP_TO_EDGE) &&
              c.put(a::NV4097_SET_TEXTURE_FILTER{.conv = gcm::TextureConvolution::QUINCUNX, .min = gcm::TextureMinFilter::CONVOLUTION_MIN,
                                                 .mag = gcm::TextureMagFilter::CONVOLUTION_MAG}, 0));
    } else {
        CHECK(bindTexture(c, 0, GpuTexture{L.resolved, W, H, 1}, false, gcm::TextureWrap::CLAMP_TO_EDGE));
    }
    if (Status s = fullScreenTriangle(w); !s) return s;
    return passEnd(w, kPassToneMap);
}

FrameRenderer::Impl::LightPlan FrameRenderer::Impl::planLight(uint32_t index, const FrameView& lv) const {
    const Light& l = scene.lights[index];
    const float range = std::max(l.range, 1e-3f);
    LightPlan plan;
    // The volume's bounding sphere (a point light's sphere; a cone's apex sphere, conservative);
    // the polygonal volume reaches a little beyond the range.
    plan.radius = range * 1.1f;
    Bounds b;
    b.extend(l.position - glm::vec3(plan.radius)), b.extend(l.position + glm::vec3(plan.radius));
    // Culled on the SPU (the job writes nothing) — except in the reference, which draws every light.
    if (!opt.reference && !lv.frustum.visible(b)) return plan;
    plan.viewCentre = glm::vec3(lv.view * glm::vec4(l.position, 1.0f));
    const float dist = glm::length(plan.viewCentre);
    // The camera inside the volume, or the volume through the near plane: one pass, no stencil.
    const bool inside = dist < plan.radius + lv.znear * 2.0f || -plan.viewCentre.z - plan.radius < lv.znear;
    plan.angular = dist > plan.radius ? 2.0f * std::asin(std::min(1.0f, plan.radius / dist)) : 3.14159265f;
    if (opt.reference) plan.mode = LightMode::kFullScreen;
    else if (inside) plan.mode = LightMode::kInside;
    else if (!opt.lightStencil || plan.angular < opt.smallLightFraction * lv.diagonalFov) plan.mode = LightMode::kDepthBoundsOnly;
    else plan.mode = LightMode::kStencil;
    // Shadows fade out with the light's angular size: full at twice the light's minimum, none
    // below it (the cheaper unshadowed program runs and no shadow map is rendered).
    if (shadowCandidate(index)) {
        const float size = plan.angular / lv.diagonalFov, m = std::max(l.minShadowSize, 1e-4f);
        plan.shadowStrength = std::clamp((size - m) / m, 0.0f, 1.0f);
        const float fov = 2.0f * std::min(l.outerCone, 1.45f) + 0.05f;
        const glm::vec3 dir = glm::normalize(l.direction);
        const glm::vec3 up = std::abs(dir.y) < 0.99f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
        plan.shadowViewProj = glm::perspective(fov, 1.0f, std::max(0.05f, range * 0.02f), range) *
                              glm::lookAt(l.position, l.position + dir, up);
    }
    return plan;
}

Status FrameRenderer::Impl::writeShadowMap(alloc::SubListWriter& w, uint32_t index, const FrameView& lv, double t, uint64_t& casters) {
    const LightPlan plan = planLight(index, lv);
    if (plan.mode == LightMode::kCulled || plan.shadowStrength <= 0.0f) return {};  // no shadow map this frame
    const Light& l = scene.lights[index];
    const bool query = opt.lightQueries && (plan.mode == LightMode::kStencil || plan.mode == LightMode::kDepthBoundsOnly);
    const uint32_t report = (kFirstLightReport + index) * gpu::kReportStride;
    const float S = static_cast<float>(kShadowMapSize);
    const float scale[4] = {S / 2, -S / 2, 0.5f, 0.0f}, offset[4] = {S / 2, S / 2, 0.5f, 0.0f};
    uint32_t sw[4], ow[4];
    for (int i = 0; i < 4; ++i) sw[i] = f2u(scale[i]), ow[i] = f2u(offset[i]);
    if (Status s = w.ensure(96); !s) return s;
    cmdbuf::CommandWriter& c = w.writer();
    // Under conditional rendering on the light's query: an invisible light renders no shadow map
    // (its clear is skipped too), with no read-back by the CPU.
    bool ok = !query || c.put(a::NV4097_SET_RENDER_ENABLE{.mode = gcm::RenderEnableMode::conditional, .report = report});
    ok = ok &&
         c.put(a::NV4097_SET_SURFACE_FORMAT{.color = gcm::SurfaceColorFormat::A8R8G8B8, .depth = gcm::SurfaceDepthFormat::Z24S8,
                                            .type = gcm::SurfaceType::PITCH, .antialias = gcm::SurfaceAntialias::CENTER_1}) &&
         c.put(a::NV4097_SET_SURFACE_COLOR_TARGET{.target = gcm::SurfaceTarget::NONE}) &&
         c.put(a::NV4097_SET_SURFACE_ZETA_OFFSET{.offset = res.shadowMaps[index]}) &&
         c.put(a::NV4097_SET_SURFACE_PITCH_Z{.pitch = kShadowMapSize * 4}) &&
         c.put(a::NV4097_SET_SURFACE_CLIP_HORIZONTAL{.x = 0, .width = kShadowMapSize}) &&
         c.put(a::NV4097_SET_SURFACE_CLIP_VERTICAL{.y = 0, .height = kShadowMapSize}) &&
         c.put(a::NV4097_SET_SCISSOR_HORIZONTAL{.x = 0, .width = kShadowMapSize}) &&
         c.put(a::NV4097_SET_SCISSOR_VERTICAL{.y = 0, .height = kShadowMapSize}) &&
         c.putArray(Method::NV4097_SET_VIEWPORT_SCALE, 0, sw) && c.putArray(Method::NV4097_SET_VIEWPORT_OFFSET, 0, ow) &&
         c.put(a::NV4097_SET_DEPTH_BOUNDS_TEST_ENABLE{.enable = false}) && c.put(a::NV4097_SET_STENCIL_TEST_ENABLE{.enable = false}) &&
         c.put(a::NV4097_SET_BLEND_ENABLE{.enable = false}) && c.put(a::NV4097_SET_COLOR_MASK{}) &&
         c.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = true}) && c.put(a::NV4097_SET_DEPTH_FUNC{.func = gcm::CompareFunc::LESS}) &&
         c.put(a::NV4097_SET_DEPTH_MASK{.enable = true}) && c.put(a::NV4097_SET_CULL_FACE_ENABLE{.enable = false}) &&
         c.put(a::NV4097_SET_ZSTENCIL_CLEAR_VALUE{.stencil = 0, .depth = 0xFFFFFF}) && c.put(a::NV4097_SET_STENCIL_MASK{.mask = 0xFF}) &&
         c.putRaw(Method::NV4097_CLEAR_SURFACE, 0, 0x3) &&
         c.put(a::NV4097_SET_SHADER_PROGRAM{.location = 0, .offset = 0}) /* the null program: depth only */ &&
         c.put(a::NV4097_SET_TRANSFORM_PROGRAM_START{kVpLightVolume});
    for (uint32_t i = 1; i <= kAttrBaked; ++i)
        ok = ok && c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 0, .stride = 0}, i);
    CHECK(ok);
    // Shadow-caster culling (the notes): an object casts only if it is in the light's frustum and
    // its shadow can fall into the camera's (its bounds swept away from the light to the range),
    // and only if it is big enough on screen and in the shadow map (per-object thresholds, scaled
    // by the light's bias).
    const Frustum lightFrustum = Frustum::from(plan.shadowViewProj, false);
    const float shadowFov = 2.0f * std::min(l.outerCone, 1.45f) + 0.05f;
    for (uint32_t oi = 0; oi < scene.objects.size(); ++oi) {
        const Object& o = scene.objects[oi];
        if (!o.castsShadows || o.mesh < 0) continue;
        const GpuMesh& gm = res.meshes[static_cast<size_t>(o.mesh)];
        if (gm.indexCount == 0) continue;
        const glm::mat4 world = scene.objectWorld(oi, t);
        const Bounds b = scene.meshes[static_cast<size_t>(o.mesh)].bounds.transformed(world);
        if (!lightFrustum.visible(b)) continue;
        const glm::vec3 centre = b.center();
        const float r = b.radius();
        const glm::vec3 away = centre - l.position;
        const float dl = glm::length(away);
        Bounds swept = b;
        if (dl > 1e-4f) swept.extend(b.transformed(glm::translate(glm::mat4(1.0f), away / dl * std::max(0.0f, l.range - dl))));
        if (!lv.frustum.visible(swept)) continue;
        const float dc = glm::length(centre - lv.eye);
        const float onScreen = dc > r ? 2.0f * std::asin(r / dc) : 3.14159265f;
        const float inMap = (dl > r ? 2.0f * std::asin(r / dl) : 3.14159265f) * (lv.diagonalFov / shadowFov);
        if (onScreen < o.minScreenSize * l.casterBias || inMap < o.minShadowMapSize * l.casterBias) continue;
        ++casters;
        std::vector<float> mvp;
        pushRows(mvp, plan.shadowViewProj * world);
        if (Status s = w.ensure(constantWords(mvp.size()) + 16); !s) return s;
        cmdbuf::CommandWriter& cw = w.writer();
        CHECK(putConstants(cw, 0, mvp) &&
              cw.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 3, .stride = kMeshVertexStride}, 0) &&
              cw.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = gm.vertices}, 0) &&
              cw.put(a::NV4097_SET_INDEX_ARRAY_ADDRESS{.offset = gm.indices}) &&
              cw.put(a::NV4097_SET_INDEX_ARRAY_DMA{.location = gcm::Location::LOCAL, .type = gcm::IndexType::U32}) &&
              cw.put(a::NV4097_SET_BEGIN_END{.primitive = gcm::Primitive::TRIANGLES}));
        if (Status s = drawIndexedAndEnd(w, gm.indexCount); !s) return s;
    }
    if (Status s = w.ensure(4); !s) return s;
    CHECK(w.writer().put(a::NV4097_SET_RENDER_ENABLE{.mode = gcm::RenderEnableMode::always, .report = 0}));
    return {};
}

Status FrameRenderer::Impl::writeLight(alloc::SubListWriter& w, uint32_t index, const FrameView& lv, LightPart part) {
    const Light& l = scene.lights[index];
    // Spot lights: the cone volume. A Frankenstein light also lights outside its cone (as a point
    // light), so its volume is the sphere.
    const bool spot = l.type == LightType::kSpot;
    const float range = std::max(l.range, 1e-3f);
    const LightPlan plan = planLight(index, lv);
    const LightMode mode = plan.mode;
    if (mode == LightMode::kCulled) return {};
    const glm::vec3 cv = plan.viewCentre;
    const float radius = plan.radius;
    const bool shadowed = plan.shadowStrength > 0.0f;
    const bool shading = part != LightPart::kBeforeShade;
    const bool beforeShade = part != LightPart::kShade;
    if (!shading && (mode == LightMode::kInside || mode == LightMode::kFullScreen)) return {};  // one pass, in the shade part

    // The program descriptor: the light in view space, the inverse projection, the shadow map.
    const bool frankenstein = l.type == LightType::kFrankenstein;
    std::optional<uint32_t> io, ioPoint;
    if (shading) {
        const glm::vec3 pv = glm::vec3(lv.view * glm::vec4(l.position, 1.0f));
        const glm::vec3 dv = glm::normalize(glm::mat3(lv.view) * l.direction);
        const glm::vec3 radiance = l.color * l.intensity;
        const float cosOuter = std::cos(std::min(l.outerCone, 1.45f)), cosInner = std::cos(std::min(l.innerCone, l.outerCone));
        std::vector<float> k = {pv.x, pv.y, pv.z, range, radiance.x, radiance.y, radiance.z, 0.0f,
                                dv.x, dv.y, dv.z, cosOuter, cosInner, 0.0f, 0.0f, 0.0f};
        pushRows(k, lv.invProj);
        k.insert(k.end(), {static_cast<float>(opt.width), static_cast<float>(opt.height), static_cast<float>(res.layout.sx),
                           static_cast<float>(res.layout.sy)});
        if (frankenstein) {
            // The point part (outside the cone, unshadowed) has its own descriptor.
            std::vector<uint32_t> pd = {kFpLightFrankenstein, kLightFpConstants};
            for (float f : k) pd.push_back(f2u(f));
            // Both descriptors and the light's commands share one chunk.
            auto d = w.embedData(pd, static_cast<uint32_t>(2 + k.size() + (shadowed ? 20 : 0)) + 1 + kLightCommandWords);
            if (!d) return d.error();
            ioPoint = *d;
        }
        // The light (a Frankenstein light's cone part is a spot).
        uint32_t program = l.type == LightType::kPoint ? kFpLightPoint : kFpLightSpot;
        if (shadowed) {
            program = kFpLightSpotShadowed;
            pushRows(k, plan.shadowViewProj * glm::inverse(lv.view));
            k.insert(k.end(), {plan.shadowStrength, l.depthBias, 2.0f / static_cast<float>(kShadowMapSize), opt.reference ? 1.0f : 0.0f});
        }
        std::vector<uint32_t> desc = {program, shadowed ? kShadowedLightFpConstants : kLightFpConstants};
        for (float f : k) desc.push_back(f2u(f));
        auto d = w.embedData(desc, kLightCommandWords);
        if (!d) return d.error();
        io = *d;
    }
    // The volumes: a sphere of the range; a cone of the range along the light's axis (the outer
    // angle; a Frankenstein light also uses its inner cone for the stencil composition).
    auto coneModel = [&](float angle) {
        const float r = range * std::tan(std::min(angle, 1.45f));  // the cone's base radius
        const glm::vec3 z = -glm::normalize(l.direction);
        const glm::vec3 up = std::abs(z.y) < 0.99f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
        const glm::vec3 x = glm::normalize(glm::cross(up, z)), y = glm::cross(z, x);
        return glm::mat4(glm::vec4(x * r, 0), glm::vec4(y * r, 0), glm::vec4(z * range, 0), glm::vec4(l.position, 1));
    };
    const glm::mat4 sphereModel = glm::translate(glm::mat4(1.0f), l.position) * glm::scale(glm::mat4(1.0f), glm::vec3(range));
    enum class Volume { kSphere, kCone, kInnerCone };
    uint32_t count = 0;
    // Depth bounds: the volume's nearest and furthest view depth, as window depth.
    auto windowDepth = [&](float viewZ) {
        const glm::vec4 c = lv.proj * glm::vec4(0, 0, viewZ, 1);
        return std::clamp(c.z / c.w * 0.5f + 0.5f, 0.0f, 1.0f);
    };
    const float zNear = -cv.z - radius, zFar = -cv.z + radius;
    const float dbMin = zNear <= lv.znear ? 0.0f : windowDepth(-zNear);
    const float dbMax = windowDepth(-std::max(zFar, lv.znear * 1.001f));
    const bool depthBounds = opt.lightDepthBounds && mode != LightMode::kFullScreen;
    const bool query = opt.lightQueries && (mode == LightMode::kStencil || mode == LightMode::kDepthBoundsOnly);
    const uint32_t report = (kFirstLightReport + index) * gpu::kReportStride;

    if (Status s = w.ensure(kLightVolumeWords); !s) return s;
    cmdbuf::CommandWriter& c = w.writer();
    auto volume = [&](uint32_t cullFace, uint32_t depthFunc) {
        bool ok = c.put(a::NV4097_SET_CULL_FACE{.face = cullFace}) && c.put(a::NV4097_SET_DEPTH_FUNC{.func = depthFunc}) &&
                  c.put(a::NV4097_SET_BEGIN_END{.primitive = gcm::Primitive::TRIANGLES});
        const uint32_t drawWords = (count + 255) / 256;
        for (uint32_t first = 0, i = 0; i < drawWords; ++i, first += 256)
            ok = ok && c.put(a::NV4097_DRAW_INDEX_ARRAY{.first = first, .count = std::min(256u, count - first)});
        return ok && c.put(a::NV4097_SET_BEGIN_END{.primitive = gcm::Primitive::END});
    };
    auto colorWrites = [&](bool on) {
        return c.put(a::NV4097_SET_COLOR_MASK{.b = on, .g = on, .r = on, .a = on});
    };
    auto stencil = [&](bool enable, uint32_t func, uint32_t zpass, uint32_t zfail, uint32_t ref = 1, uint32_t funcMask = 0xFF,
                       uint32_t writeMask = 0xFF) {
        return c.put(a::NV4097_SET_STENCIL_TEST_ENABLE{.enable = enable}) && c.put(a::NV4097_SET_STENCIL_FUNC{.func = func}) &&
               c.put(a::NV4097_SET_STENCIL_FUNC_REF{.ref = ref}) && c.put(a::NV4097_SET_STENCIL_FUNC_MASK{.mask = funcMask}) &&
               c.put(a::NV4097_SET_STENCIL_MASK{.mask = writeMask}) && c.put(a::NV4097_SET_STENCIL_OP_FAIL{.op = gcm::StencilOp::KEEP}) &&
               c.put(a::NV4097_SET_STENCIL_OP_ZFAIL{.op = zfail}) && c.put(a::NV4097_SET_STENCIL_OP_ZPASS{.op = zpass});
    };
    bool ok = c.put(a::NV4097_SET_DEPTH_BOUNDS_TEST_ENABLE{.enable = depthBounds}) &&
              c.put(a::NV4097_SET_DEPTH_BOUNDS_MIN{.value = dbMin}) && c.put(a::NV4097_SET_DEPTH_BOUNDS_MAX{.value = dbMax});
    if (shadowed && shading)
        ok = ok && bindTexture(c, 4, GpuTexture{res.shadowMaps[index], kShadowMapSize, kShadowMapSize, 1}, true,
                               gcm::TextureWrap::CLAMP_TO_EDGE, gcm::TextureFormat::DEPTH24_D8) &&
             c.put(a::NV4097_SET_TEXTURE_ADDRESS{.wrap_s = gcm::TextureWrap::CLAMP_TO_EDGE, .wrap_t = gcm::TextureWrap::CLAMP_TO_EDGE,
                                                 .wrap_r = gcm::TextureWrap::CLAMP_TO_EDGE, .zfunc = gcm::TextureZfunc::LEQUAL}, 4);
    if (mode == LightMode::kFullScreen) {
        CHECK(ok && stencil(false, gcm::CompareFunc::ALWAYS, gcm::StencilOp::KEEP, gcm::StencilOp::KEEP) &&
              c.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = false}) && c.put(a::NV4097_SET_CULL_FACE_ENABLE{.enable = false}) &&
              colorWrites(true));
        if (frankenstein) {
            CHECK(c.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::MAIN, .offset = *ioPoint}));
            if (Status s = fullScreenTriangle(w); !s) return s;
            if (Status s = w.ensure(4); !s) return s;
        }
        CHECK(w.writer().put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::MAIN, .offset = *io}));
        return fullScreenTriangle(w);
    }
    auto bindVolume = [&](Volume v) {
        const bool isCone = v != Volume::kSphere;
        std::vector<float> mvp;
        pushRows(mvp, lv.viewProj * (isCone ? coneModel(v == Volume::kCone ? l.outerCone : l.innerCone) : sphereModel));
        count = isCone ? res.coneIndices : res.sphereIndices;
        return putConstants(c, 0, mvp) &&
               c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = isCone ? res.coneVb : res.sphereVb}, 0) &&
               c.put(a::NV4097_SET_INDEX_ARRAY_ADDRESS{.offset = isCone ? res.coneIb : res.sphereIb});
    };
    // The light's own volume (a Frankenstein light's first one is its sphere).
    const Volume own = spot ? Volume::kCone : Volume::kSphere;
    ok = ok && c.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = true}) && c.put(a::NV4097_SET_CULL_FACE_ENABLE{.enable = true}) &&
         c.put(a::NV4097_SET_TRANSFORM_PROGRAM_START{kVpLightVolume}) &&
         c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 3, .stride = 12}, 0);
    for (uint32_t i = 1; i <= kAttrBaked; ++i)
        ok = ok && c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 0, .stride = 0}, i);
    ok = ok && c.put(a::NV4097_SET_INDEX_ARRAY_DMA{.location = gcm::Location::LOCAL, .type = gcm::IndexType::U32}) && bindVolume(own);
    if (mode == LightMode::kInside) {
        // Back faces with GEQUAL: the pixels in front of the volume's far boundary. A Frankenstein
        // light: its point part in the sphere, then its spot part in the cone.
        ok = ok && stencil(false, gcm::CompareFunc::ALWAYS, gcm::StencilOp::KEEP, gcm::StencilOp::KEEP) && colorWrites(true);
        if (frankenstein)
            ok = ok && c.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::MAIN, .offset = *ioPoint}) &&
                 volume(gcm::CullFace::FRONT, gcm::CompareFunc::GEQUAL) && bindVolume(Volume::kCone);
        CHECK(ok && c.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::MAIN, .offset = *io}) &&
              volume(gcm::CullFace::FRONT, gcm::CompareFunc::GEQUAL));
        return {};
    }
    if (mode == LightMode::kStencil && beforeShade) {
        // Mark: back faces GEQUAL write 1 where they pass (0 where not), no colour, null program.
        ok = ok && colorWrites(false) && c.put(a::NV4097_SET_SHADER_PROGRAM{.location = 0, .offset = 0}) /* the null program */ &&
             stencil(true, gcm::CompareFunc::ALWAYS, gcm::StencilOp::REPLACE, gcm::StencilOp::ZERO) &&
             volume(gcm::CullFace::FRONT, gcm::CompareFunc::GEQUAL);
    }
    const bool useStencil = mode == LightMode::kStencil;
    // Front faces LEQUAL (+ stencil = 1). The query pass clears the marks that fail the depth
    // test; the shade pass the ones that pass, so the stencil is 0 again after every light.
    if (query && beforeShade) {
        ok = ok && colorWrites(false) && c.put(a::NV4097_SET_SHADER_PROGRAM{.location = 0, .offset = 0}) /* the null program */ &&
             stencil(useStencil, gcm::CompareFunc::EQUAL, gcm::StencilOp::KEEP, gcm::StencilOp::ZERO) &&
             c.put(a::NV4097_CLEAR_REPORT_VALUE{.type = gcm::ReportType::ZPASS_PIXEL_CNT}) &&
             c.put(a::NV4097_SET_ZPASS_PIXEL_COUNT_ENABLE{.enable = true}) && volume(gcm::CullFace::BACK, gcm::CompareFunc::LEQUAL) &&
             c.put(a::NV4097_SET_ZPASS_PIXEL_COUNT_ENABLE{.enable = false}) &&
             c.put(a::NV4097_GET_REPORT{.offset = report, .type = gcm::ReportType::ZPASS_PIXEL_CNT});
    }
    if (!shading) {
        CHECK(ok);
        return {};
    }
    if (query) ok = ok && c.put(a::NV4097_SET_RENDER_ENABLE{.mode = gcm::RenderEnableMode::conditional, .report = report});
    if (frankenstein && useStencil) {
        // The notes' stencil composition. Bit 0 marks the sphere (above); bit 1 marks the inner
        // cone (back faces GEQUAL set it, front faces clear it where they fail LEQUAL), where the
        // point part is zero. The point part shades the sphere outside the inner cone, the spot
        // part (shadowed) the cone; a last pass clears both bits.
        ok = ok && colorWrites(false) && c.put(a::NV4097_SET_SHADER_PROGRAM{.location = 0, .offset = 0}) && bindVolume(Volume::kInnerCone) &&
             stencil(true, gcm::CompareFunc::EQUAL, gcm::StencilOp::REPLACE, gcm::StencilOp::KEEP, 3, 1, 2) &&
             volume(gcm::CullFace::FRONT, gcm::CompareFunc::GEQUAL) &&
             stencil(true, gcm::CompareFunc::EQUAL, gcm::StencilOp::KEEP, gcm::StencilOp::ZERO, 3, 1, 2) &&
             volume(gcm::CullFace::BACK, gcm::CompareFunc::LEQUAL) && colorWrites(true) && bindVolume(Volume::kSphere) &&
             c.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::MAIN, .offset = *ioPoint}) &&
             stencil(true, gcm::CompareFunc::EQUAL, gcm::StencilOp::KEEP, gcm::StencilOp::KEEP, 1, 3, 0) &&
             volume(gcm::CullFace::BACK, gcm::CompareFunc::LEQUAL) && bindVolume(Volume::kCone) &&
             c.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::MAIN, .offset = *io}) &&
             stencil(true, gcm::CompareFunc::EQUAL, gcm::StencilOp::KEEP, gcm::StencilOp::KEEP, 1, 1, 0) &&
             volume(gcm::CullFace::BACK, gcm::CompareFunc::LEQUAL) && colorWrites(false) && bindVolume(Volume::kSphere) &&
             c.put(a::NV4097_SET_SHADER_PROGRAM{.location = 0, .offset = 0}) &&
             stencil(true, gcm::CompareFunc::ALWAYS, gcm::StencilOp::ZERO, gcm::StencilOp::ZERO, 0, 0xFF, 3) &&
             volume(gcm::CullFace::BACK, gcm::CompareFunc::LEQUAL);
    } else {
        if (frankenstein)  // without stencil: the point part in the sphere, then the spot part in the cone
            ok = ok && colorWrites(true) && c.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::MAIN, .offset = *ioPoint}) &&
                 stencil(false, gcm::CompareFunc::ALWAYS, gcm::StencilOp::KEEP, gcm::StencilOp::KEEP) &&
                 volume(gcm::CullFace::BACK, gcm::CompareFunc::LEQUAL) && bindVolume(Volume::kCone);
        ok = ok && colorWrites(true) && c.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::MAIN, .offset = *io}) &&
             stencil(useStencil, gcm::CompareFunc::EQUAL, gcm::StencilOp::ZERO, gcm::StencilOp::ZERO) &&
             volume(gcm::CullFace::BACK, gcm::CompareFunc::LEQUAL);
    }
    if (query) ok = ok && c.put(a::NV4097_SET_RENDER_ENABLE{.mode = gcm::RenderEnableMode::always, .report = 0});
    CHECK(ok);
    return {};
}

void FrameRenderer::Impl::readImages(FrameImages& out, uint64_t& gbufferHash) {
    const gpu::RsxMemory& mem = runner->rsx().memory();
    const Layout& L = res.layout;
    const uint32_t W = opt.width, H = opt.height;
    out.width = W, out.height = H;
    auto read = [&](uint32_t offset, size_t bytes) {
        std::vector<uint32_t> v(bytes / 4);
        CHECK(mem.readLocal(offset, std::as_writable_bytes(std::span(v))));
        return v;
    };
    const std::vector<uint32_t> ldr = read(L.ldr, size_t{W} * H * 4);
    const std::vector<uint32_t> hdr = read(L.resolved, size_t{W} * H * 4);
    out.ldr.resize(size_t{W} * H * 4);
    out.hdr.resize(size_t{W} * H * 4);
    for (size_t i = 0; i < size_t{W} * H; ++i) {
        const uint32_t v = ldr[i], h = hdr[i];
        out.ldr[i * 4 + 0] = static_cast<uint8_t>(v >> 16), out.ldr[i * 4 + 1] = static_cast<uint8_t>(v >> 8);
        out.ldr[i * 4 + 2] = static_cast<uint8_t>(v), out.ldr[i * 4 + 3] = static_cast<uint8_t>(v >> 24);
        out.hdr[i * 4 + 0] = static_cast<float>((h >> 16) & 0xFF) / 255.0f * kAccumScale;
        out.hdr[i * 4 + 1] = static_cast<float>((h >> 8) & 0xFF) / 255.0f * kAccumScale;
        out.hdr[i * 4 + 2] = static_cast<float>(h & 0xFF) / 255.0f * kAccumScale;
        out.hdr[i * 4 + 3] = 1.0f;
    }
    // The G-buffer: all samples hashed, sample 0 of each pixel decoded into named channels.
    const size_t surfaceBytes = size_t{L.colorPitch} * H * L.sy;
    std::vector<uint32_t> rt[4];
    uint64_t h = 0xCBF29CE484222325ull;
    for (int i = 0; i < 4; ++i) rt[i] = read(L.rt[i], surfaceBytes), h = fnv1a(rt[i].data(), surfaceBytes, h);
    const std::vector<uint32_t> zs = read(L.zeta, surfaceBytes);
    gbufferHash = fnv1a(zs.data(), surfaceBytes, h);
    static const char* const kNames[] = {"depth", "stencil", "accum.R", "accum.G", "accum.B", "accum.intensity",
                                         "normal.X", "normal.Y", "motion.X", "motion.Y", "spec.power", "spec.intensity",
                                         "albedo.R", "albedo.G", "albedo.B", "sun.occlusion"};
    out.gbuffer.clear();
    for (const char* n : kNames) out.gbuffer.push_back({n, std::vector<float>(size_t{W} * H)});
    const uint32_t stride = L.colorPitch / 4;
    auto byte = [](uint32_t v, int shift) { return static_cast<float>((v >> shift) & 0xFF) / 255.0f; };
    for (uint32_t y = 0; y < H; ++y)
        for (uint32_t x = 0; x < W; ++x) {
            const size_t s = size_t{y} * L.sy * stride + size_t{x} * L.sx;  // sample 0
            const size_t p = size_t{y} * W + x;
            const uint32_t z = zs[s], r0 = rt[0][s], r1 = rt[1][s], r2 = rt[2][s], r3 = rt[3][s];
            float* ch[16];
            for (int i = 0; i < 16; ++i) ch[i] = &out.gbuffer[static_cast<size_t>(i)].data[p];
            *ch[0] = static_cast<float>(z >> 8) / 16777215.0f;
            *ch[1] = static_cast<float>(z & 0xFF);
            *ch[2] = byte(r0, 16) * kAccumScale, *ch[3] = byte(r0, 8) * kAccumScale, *ch[4] = byte(r0, 0) * kAccumScale;
            *ch[5] = byte(r0, 24) * kAccumScale;
            // A8R8G8B8 word 0xAARRGGBB: R,G hold X's FP16 bits (high, low), B,A hold Y's.
            const auto hx = static_cast<uint16_t>(((r1 >> 16) & 0xFF) << 8 | ((r1 >> 8) & 0xFF));
            const auto hy = static_cast<uint16_t>((r1 & 0xFF) << 8 | ((r1 >> 24) & 0xFF));
            *ch[6] = halfToFloat(hx), *ch[7] = halfToFloat(hy);
            *ch[8] = (static_cast<float>((r2 >> 16) & 0xFF) - 128.0f) / kMotionStepsPerPixel;
            *ch[9] = (static_cast<float>((r2 >> 8) & 0xFF) - 128.0f) / kMotionStepsPerPixel;
            *ch[10] = std::exp2(byte(r2, 0) * kSpecPowerLog2Range);
            *ch[11] = byte(r2, 24);
            for (int i = 0; i < 3; ++i) {
                const float g = byte(r3, 16 - 8 * i);
                *ch[12 + i] = g * g;
            }
            *ch[15] = byte(r3, 24);
        }
}

Result<FrameResult> FrameRenderer::Impl::render(uint64_t frame, const Camera& camera, bool wantImages) {
    FrameResult result;
    FrameStats& st = result.stats;
    st.frame = frame;
    const double t = static_cast<double>(frame) * opt.frameSeconds;
    const double tPrev = t - opt.frameSeconds;
    const FrameView lv = FrameView::from(camera, opt.width, opt.height);

    // The PPU's part: order the objects front to back (early depth rejection in the geometry
    // pass), then split them over the geometry jobs by triangle count. Culling is the jobs' work.
    const glm::vec3 eye = lv.eye;
    std::vector<uint32_t> order;
    std::vector<float> distance(scene.objects.size());
    for (uint32_t i = 0; i < scene.objects.size(); ++i) {
        const Object& o = scene.objects[i];
        if (o.mesh < 0 || static_cast<size_t>(o.mesh) >= scene.meshes.size()) continue;
        const Bounds b = scene.meshes[static_cast<size_t>(o.mesh)].bounds.transformed(scene.objectWorld(i, t));
        distance[i] = glm::length(glm::clamp(eye, b.min, b.max) - eye);
        order.push_back(i);
    }
    std::stable_sort(order.begin(), order.end(), [&](uint32_t x, uint32_t y) { return distance[x] < distance[y]; });
    const size_t total = scene.triangleCount();
    std::vector<std::span<const uint32_t>> parts;
    {
        const size_t per = std::max<size_t>(1, (total + opt.geometryJobs - 1) / opt.geometryJobs);
        size_t begin = 0, acc = 0;
        for (size_t i = 0; i < order.size(); ++i) {
            acc += scene.meshes[static_cast<size_t>(scene.objects[order[i]].mesh)].triangleCount();
            if (acc >= per * (parts.size() + 1) || i + 1 == order.size()) {
                parts.emplace_back(order.data() + begin, i + 1 - begin);
                begin = i + 1;
            }
        }
    }

    std::atomic<uint64_t> visible{0}, triangles{0};
    std::vector<ListJob> jobs;
    jobs.push_back({"setup", [this](alloc::SubListWriter& w, int) { return writeSetup(w); }});
    for (size_t j = 0; j < parts.size(); ++j) {
        const bool last = j + 1 == parts.size();
        jobs.push_back({"geometry " + std::to_string(j), [&, j, last](alloc::SubListWriter& w, int) -> Status {
                            Status s = writeGeometry(w, parts[j], lv, t, tPrev, visible, triangles);
                            if (s && last) s = passEnd(w, kPassGeometry);
                            return s;
                        }});
    }
    if (parts.empty())
        jobs.push_back({"geometry", [this](alloc::SubListWriter& w, int) { return passEnd(w, kPassGeometry); }});
    jobs.push_back({"sky", [this](alloc::SubListWriter& w, int) { return writeSky(w); }});

    // The lights: one job each, out of order on the SPUs like every other list.
    const size_t lightCount = opt.lights ? scene.lights.size() : 0;
    std::vector<LightMode> modes(lightCount, LightMode::kCulled);
    std::vector<uint8_t> shadowed(lightCount, 0);
    std::atomic<uint64_t> casters{0};
    // RT0 only, additive, the G-buffer's depth and stencil and its layers on units 0–3.
    auto lightState = [this](alloc::SubListWriter& w) -> Status {
        if (Status s = w.ensure(160); !s) return s;
        cmdbuf::CommandWriter& c = w.writer();
        if (Status s = surfaceGBuffer(c); !s) return s;
        CHECK(c.put(a::NV4097_SET_SURFACE_COLOR_TARGET{.target = gcm::SurfaceTarget::TARGET_0}) &&
              c.put(a::NV4097_SET_DEPTH_MASK{.enable = false}) && c.put(a::NV4097_SET_BLEND_ENABLE{.enable = true}) &&
              c.put(a::NV4097_SET_BLEND_FUNC_SFACTOR{.rgb = gcm::BlendFactor::ONE, .alpha = gcm::BlendFactor::ONE}) &&
              c.put(a::NV4097_SET_BLEND_FUNC_DFACTOR{.rgb = gcm::BlendFactor::ONE, .alpha = gcm::BlendFactor::ONE}) &&
              c.put(a::NV4097_SET_BLEND_EQUATION{.rgb = gcm::BlendEquation::FUNC_ADD, .alpha = gcm::BlendEquation::FUNC_ADD}) &&
              bindGBuffer(c));
        return {};
    };
    for (size_t i = 0; i < lightCount; ++i) {
        const uint32_t li = static_cast<uint32_t>(i);
        const bool last = i + 1 == lightCount;
        auto finish = [&, last](alloc::SubListWriter& w, Status s) {
            if (s && last) s = passEnd(w, kPassLights);
            return s;
        };
        if (!shadowCandidate(li)) {
            // One job: the light's whole sequence.
            jobs.push_back({"light " + std::to_string(i), [&, li, finish](alloc::SubListWriter& w, int) -> Status {
                                Status s = lightState(w);
                                if (s) s = writeLight(w, li, lv, LightPart::kWhole);
                                modes[li] = planLight(li, lv).mode;
                                return finish(w, s);
                            }});
            continue;
        }
        // A shadow-casting spot: its query, then its shadow map (its own job, under conditional
        // rendering on that query), then its shading — three slots, three SPU jobs.
        jobs.push_back({"light " + std::to_string(i) + " query", [&, li](alloc::SubListWriter& w, int) -> Status {
                            Status s = lightState(w);
                            return s ? writeLight(w, li, lv, LightPart::kBeforeShade) : s;
                        }});
        jobs.push_back({"shadow map " + std::to_string(i), [&, li](alloc::SubListWriter& w, int) -> Status {
                            uint64_t n = 0;
                            Status s = writeShadowMap(w, li, lv, t, n);
                            casters.fetch_add(n, std::memory_order_relaxed);
                            return s;
                        }});
        jobs.push_back({"light " + std::to_string(i) + " shade", [&, li, finish](alloc::SubListWriter& w, int) -> Status {
                            Status s = lightState(w);
                            if (s) s = writeLight(w, li, lv, LightPart::kShade);
                            const LightPlan plan = planLight(li, lv);
                            modes[li] = plan.mode;
                            shadowed[li] = plan.mode != LightMode::kCulled && plan.shadowStrength > 0.0f;
                            return finish(w, s);
                        }});
    }
    if (lightCount == 0)
        jobs.push_back({"lights", [this](alloc::SubListWriter& w, int) { return passEnd(w, kPassLights); }});
    jobs.push_back({"post", [this](alloc::SubListWriter& w, int) { return writePost(w); }});

    observer.begin();
    const gpu::RsxCounters c0 = runner->rsx().counters();
    auto r = runner->runFrame(jobs);
    // A violation comes first: a fault or a wrong list after it is its consequence (poisoned
    // memory faults the RSX when it is executed or read as a program).
    if (const display::ReuseReport rr = runner->reuseReport(); rr.violations > 0)
        return Error{"the reuse checker found " + std::to_string(rr.violations) + " violation(s)", "frame " + std::to_string(frame),
                     rr.first.front().describe(), ExitCode::kCheckFailed};
    if (!r) return r.error();
    const gpu::RsxCounters c1 = runner->rsx().counters();
    st.passes = observer.passes();
    st.hostMs = r->seconds * 1e3;
    st.estRsxMs = static_cast<double>(c1.gpuCycles - c0.gpuCycles) / gpu::Rsx::kClockHz * 1e3;
    st.starvationMs = static_cast<double>(r->starvationNs) / 1e6;
    st.spuStallMs = static_cast<double>(r->stallNs) / 1e6;
    st.ppuWaitMs = static_cast<double>(r->ppuWaitNs) / 1e6;
    st.fragmentsShaded = c1.fragmentsShaded - c0.fragmentsShaded;
    st.commandBytes = r->commandBytes;
    st.dataBytes = r->dataBytes;
    st.chunks = r->chunks;
    st.blocksUsed = r->blocksUsed;
    st.peakCommandMemory = runner->peakCommandMemory();
    {
        const alloc::AllocatorStats as = runner->allocator().stats();
        st.allocClaims = as.claims;
        st.allocReuses = as.reuses;
    }
    if (const display::ReuseReport rr = runner->reuseReport(); rr.enabled) {
        st.reuseChecked = true;
        st.reuseClaimsChecked = rr.claimsChecked;
        st.reuseReadsChecked = rr.readsChecked;
        st.reuseViolations = rr.violations;
        if (!rr.first.empty()) st.firstViolation = rr.first.front().describe();
    }
    st.objects = order.size();
    st.objectsVisible = visible.load();
    st.trianglesSubmitted = triangles.load();
    st.displayListJobs = jobs.size();
    st.lights.total = scene.lights.size();
    for (size_t i = 0; i < lightCount; ++i) {
        switch (modes[i]) {
            case LightMode::kCulled: ++st.lights.culled; break;
            case LightMode::kStencil: ++st.lights.stencil; break;
            case LightMode::kDepthBoundsOnly: ++st.lights.depthBoundsOnly; break;
            case LightMode::kInside: ++st.lights.inside; break;
            case LightMode::kFullScreen: ++st.lights.fullScreen; break;
        }
        // The RSX skipped the light's shading when its query counted nothing (read after the
        // frame, for the stats only: the frame itself never reads a report back).
        if (opt.lightQueries && (modes[i] == LightMode::kStencil || modes[i] == LightMode::kDepthBoundsOnly) &&
            runner->rsx().memory().readReport((kFirstLightReport + static_cast<uint32_t>(i)) * gpu::kReportStride).value == 0)
            ++st.lights.skippedByQuery;
    }
    if (!opt.lights) st.lights.culled = st.lights.total;
    for (uint8_t v : shadowed) st.lights.shadowed += v;
    st.lights.shadowCasters = casters.load();
    if (opt.trace && opt.trace->enabled()) {
        const TraceTrack track{TraceRecorder::kHostPid, 900};
        opt.trace->nameThread(track, "RSX passes");
        const auto spans = observer.spans();
        const uint64_t origin = nowNs() - opt.trace->nowNs();
        for (size_t i = 0; i < spans.size(); ++i)
            if (spans[i].second > spans[i].first)
                opt.trace->complete(kPassNames[i], "rsx", spans[i].first - origin, spans[i].second - spans[i].first,
                                    {{"frame", static_cast<int64_t>(frame)}}, track);
    }
    if (wantImages) {
        readImages(result.images, st.gbufferHash);
        st.imageHash = fnv1a(result.images.ldr.data(), result.images.ldr.size());
    } else {
        const std::vector<uint32_t> ldr = [&] {
            std::vector<uint32_t> v(size_t{opt.width} * opt.height);
            CHECK(runner->rsx().memory().readLocal(res.layout.ldr, std::as_writable_bytes(std::span(v))));
            return v;
        }();
        std::vector<uint8_t> rgba(ldr.size() * 4);
        for (size_t i = 0; i < ldr.size(); ++i)
            rgba[i * 4] = static_cast<uint8_t>(ldr[i] >> 16), rgba[i * 4 + 1] = static_cast<uint8_t>(ldr[i] >> 8),
                    rgba[i * 4 + 2] = static_cast<uint8_t>(ldr[i]), rgba[i * 4 + 3] = static_cast<uint8_t>(ldr[i] >> 24);
        st.imageHash = fnv1a(rgba.data(), rgba.size());
    }
    return result;
}

FrameRenderer::FrameRenderer() = default;
FrameRenderer::~FrameRenderer() = default;

Result<std::unique_ptr<FrameRenderer>> FrameRenderer::create(const Scene& scene, const RenderOptions& options) {
    std::unique_ptr<FrameRenderer> r(new FrameRenderer());
    r->m_impl = std::make_unique<Impl>(scene, options);
    if (Status s = r->m_impl->init(); !s) return s.error();
    return r;
}

Result<FrameResult> FrameRenderer::render(uint64_t frame, const Camera& camera, bool readImages) {
    return m_impl->render(frame, camera, readImages);
}

const RenderOptions& FrameRenderer::options() const { return m_impl->opt; }

std::string frameStatsJson(const FrameStats& s, const Scene& scene, const RenderOptions& o) {
    using nlohmann::json;
    char hash[24], ghash[24];
    std::snprintf(hash, sizeof hash, "%016llx", static_cast<unsigned long long>(s.imageHash));
    std::snprintf(ghash, sizeof ghash, "%016llx", static_cast<unsigned long long>(s.gbufferHash));
    json passes = json::array();
    for (const PassStats& p : s.passes)
        passes.push_back({{"name", p.name}, {"host_ms", p.hostMs}, {"est_rsx_ms", p.estRsxMs}, {"draws", p.draws},
                          {"vertices", p.vertices}, {"triangles_set_up", p.trianglesSetUp}, {"triangles_culled", p.trianglesCulled},
                          {"triangles_clipped", p.trianglesClipped}, {"samples_tested", p.samplesTested},
                          {"fragments_shaded", p.fragmentsShaded}, {"texture_taps", p.textureTaps}, {"rop_writes", p.ropWrites},
                          {"rejected_depth_bounds", p.rejectedDepthBounds}, {"rejected_stencil", p.rejectedStencil},
                          {"rejected_depth", p.rejectedDepth}, {"rejected_kill", p.rejectedKill}});
    size_t shadowCasting = 0;
    for (const Light& l : scene.lights) shadowCasting += l.castsShadows;
    json j = {
        {"scene", scene.source},
        {"frame", s.frame},
        {"size", {o.width, o.height}},
        {"msaa", o.msaa},
        {"spus", o.spus},
        {"allocator", std::string(alloc::strategyName(o.allocator))},
        {"image_hash", hash},
        {"gbuffer_hash", ghash},
        {"host_ms", s.hostMs},
        {"est_rsx_ms", s.estRsxMs},
        {"rsx_starvation_ms", s.starvationMs},
        {"spu_stall_ms", s.spuStallMs},
        {"ppu_wait_ms", s.ppuWaitMs},
        {"passes", passes},
        {"fragments_shaded", s.fragmentsShaded},
        {"command_bytes", s.commandBytes},
        {"gpu_data_bytes", s.dataBytes},
        {"blocks_used", s.blocksUsed},
        {"chunks", s.chunks},
        {"peak_command_memory", s.peakCommandMemory},
        {"display_list_jobs", s.displayListJobs},
        {"objects", {{"total", s.objects}, {"visible", s.objectsVisible}, {"culled", s.objects - s.objectsVisible}}},
        {"triangles_submitted", s.trianglesSubmitted},
        {"lights", {{"total", s.lights.total}, {"culled", s.lights.culled}, {"skipped_by_query", s.lights.skippedByQuery},
                    {"stencil", s.lights.stencil}, {"depth_bounds_only", s.lights.depthBoundsOnly}, {"inside", s.lights.inside},
                    {"full_screen", s.lights.fullScreen}, {"shadow_casting", shadowCasting}, {"shadowed", s.lights.shadowed},
                    {"shadow_casters", s.lights.shadowCasters}}},
        {"reference", o.reference},
    };
    if (s.reuseChecked)
        j["reuse_check"] = {{"blocks_checked", s.reuseClaimsChecked}, {"reads_checked", s.reuseReadsChecked},
                            {"violations", s.reuseViolations},
                            {"first_violation", s.firstViolation.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.firstViolation)},
                            {"inject", std::string(alloc::injectionName(o.inject))}};
    return j.dump(2);
}

}  // namespace cf::render
