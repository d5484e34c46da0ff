// The rasterizer, driven only by commands: properties with explicit expectations (fill rule,
// depth bounds on stored depth, stencil ops and funcs, blend equations, occlusion counts,
// clipping, perspective-correct varyings, MSAA, thread-count independence).
#include <cmath>
#include <cstring>
#include <random>
#include <set>
#include <vector>

#include "../support/png.h"
#include "cmdbuf/gcm.h"
#include "harness.h"

using namespace cf::gpu;
using namespace cf::gpu::test;
using cmdbuf::Method;

namespace {

// ---- programs ---------------------------------------------------------------------------------

// attr0 = clip position, attr1 -> varying 0.
void vpPassthrough(const VertexIn& in, const float*, VertexOut& out) {
    std::memcpy(out.position, in.attr[0], sizeof out.position);
    std::memcpy(out.varyings[0], in.attr[1], sizeof out.varyings[0]);
}
// colour = constant 0.
void fpConstant(FragmentQuad& q) {
    for (int c = 0; c < 4; ++c)
        for (int p = 0; p < 4; ++p) q.color[0][c][p] = q.constants[c];
}
// colour = varying 0.
void fpVarying(FragmentQuad& q) {
    for (int c = 0; c < 4; ++c)
        for (int p = 0; p < 4; ++p) q.color[0][c][p] = q.varyings[0][c][p];
}
// kill where varying0.x < 0.5, else constant 0.
void fpKill(FragmentQuad& q) {
    fpConstant(q);
    for (int p = 0; p < 4; ++p)
        if (q.varyings[0][0][p] < 0.5f) q.kill |= static_cast<uint8_t>(1u << p);
}

constexpr uint32_t kFpConstant = 1, kFpVarying = 2, kFpKill = 3;

ProgramRegistry& programs() {
    static ProgramRegistry r = [] {
        ProgramRegistry p;
        p.addVertex(0, {"passthrough", vpPassthrough, 1});
        p.addFragment(kFpConstant, {"constant", fpConstant, 0, false});
        p.addFragment(kFpVarying, {"varying", fpVarying, 1, false});
        p.addFragment(kFpKill, {"kill", fpKill, 1, true});
        return p;
    }();
    return r;
}

// ---- a render target in local memory -------------------------------------------------------------

constexpr uint32_t kColorOffset = 0x000000, kZetaOffset = 0x400000, kVertexOffset = 0x800000,
                   kProgramOffset = 0xC00000;

struct Target {
    uint32_t width, height, samples, format, bpp;
    uint32_t pitch() const { return width * (samples >= 2 ? 2 : 1) * bpp; }
    uint32_t zpitch() const { return width * (samples >= 2 ? 2 : 1) * 4; }
};

struct Raster : Fifo {
    explicit Raster(uint32_t threads = 2, RsxObserver* observer = nullptr, RasterPath path = RasterPath::kAuto, bool zcull = true,
                    RasterIsa isa = RasterIsa::kAuto)
        : Fifo(config(threads, observer, path, zcull, isa)) {}
    static RsxConfig config(uint32_t threads, RsxObserver* observer = nullptr, RasterPath path = RasterPath::kAuto, bool zcull = true,
                            RasterIsa isa = RasterIsa::kAuto) {
        RsxConfig c = smallConfig();
        c.rasterIsa = isa;
        c.programs = &programs();
        c.rasterThreads = threads;
        c.observer = observer;
        c.rasterPath = path;
        c.zcull = zcull;
        return c;
    }

    Target t{};
    uint32_t vertexCursor = kVertexOffset;

    void surface(uint32_t width, uint32_t height, uint32_t samples = 1,
                 uint32_t format = gcm::SurfaceColorFormat::A8R8G8B8) {
        t = {width, height, samples, format, format == gcm::SurfaceColorFormat::F_W32Z32Y32X32 ? 16u : 4u};
        // NDC +y up maps to row 0 at the top; z in [-1, 1] maps to [0, 1].
        const bool ok = gcm::setRenderTarget(w, {.colorFormat = format, .antialias = gcm::antialiasFor(samples),
                                                 .target = gcm::SurfaceTarget::TARGET_0, .colorOffset = {kColorOffset},
                                                 .colorPitch = {t.pitch()}, .zetaOffset = kZetaOffset, .zetaPitch = t.zpitch(),
                                                 .width = width, .height = height});
        ASSERT_TRUE(ok);
    }

    void program(uint32_t id, std::initializer_list<float> constants = {}) {
        std::vector<uint32_t> d = {id, static_cast<uint32_t>((constants.size() + 3) / 4)};
        for (float f : constants) d.push_back(std::bit_cast<uint32_t>(f));
        while ((d.size() - 2) % 4) d.push_back(0);
        static uint32_t slot = 0;
        const uint32_t at = kProgramOffset + (slot++ % 256) * 0x100;
        ASSERT_TRUE(rsx.memory().writeLocal(at, std::as_bytes(std::span(d))));
        ASSERT_TRUE(w.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::LOCAL, .offset = at}));
    }

    void clear(uint32_t color, float depth, uint32_t stencil, uint32_t mask = 0xF3) {
        ASSERT_TRUE(w.put(a::NV4097_SET_COLOR_CLEAR_VALUE::unpack(color)) &&
                    w.put(a::NV4097_SET_ZSTENCIL_CLEAR_VALUE{.stencil = stencil,
                                                             .depth = static_cast<uint32_t>(std::lround(depth * 0xFFFFFF))}) &&
                    w.put(a::NV4097_SET_STENCIL_MASK{.mask = 0xFF}) && w.putRaw(Method::NV4097_CLEAR_SURFACE, 0, mask));
    }

    // Vertices: {x, y, z, w, r, g, b, a} each; drawn as `primitive`.
    void draw(const std::vector<std::array<float, 8>>& v, uint32_t primitive = gcm::Primitive::TRIANGLES,
              const std::vector<uint32_t>& indices = {}) {
        const uint32_t base = vertexCursor;
        ASSERT_TRUE(rsx.memory().writeLocal(base, std::as_bytes(std::span(v))));
        vertexCursor += static_cast<uint32_t>(v.size() * 32);
        bool ok = w.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 4, .stride = 32}, 0) &&
                  w.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = base}, 0) &&
                  w.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 4, .stride = 32}, 1) &&
                  w.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = base + 16}, 1) &&
                  w.put(a::NV4097_SET_TRANSFORM_PROGRAM_START{.slot = 0}) &&
                  w.put(a::NV4097_SET_BEGIN_END{.primitive = primitive});
        if (indices.empty()) {
            for (uint32_t first = 0; first < v.size(); first += 256)
                ok = ok && w.put(a::NV4097_DRAW_ARRAYS{.first = first, .count = std::min<uint32_t>(256, static_cast<uint32_t>(v.size()) - first)});
        } else {
            const uint32_t ib = vertexCursor;
            ASSERT_TRUE(rsx.memory().writeLocal(ib, std::as_bytes(std::span(indices))));
            vertexCursor += static_cast<uint32_t>(indices.size() * 4 + 16) & ~15u;
            ok = ok && w.put(a::NV4097_SET_INDEX_ARRAY_ADDRESS{.offset = ib}) &&
                 w.put(a::NV4097_SET_INDEX_ARRAY_DMA{.location = gcm::Location::LOCAL, .type = gcm::IndexType::U32});
            for (uint32_t first = 0; first < indices.size(); first += 256)
                ok = ok && w.put(a::NV4097_DRAW_INDEX_ARRAY{.first = first, .count = std::min<uint32_t>(256, static_cast<uint32_t>(indices.size()) - first)});
        }
        ok = ok && w.put(a::NV4097_SET_BEGIN_END{.primitive = gcm::Primitive::END});
        ASSERT_TRUE(ok);
    }

    void stencilCount() {  // every sample a fragment reaches increments the stencil
        ASSERT_TRUE(w.put(a::NV4097_SET_STENCIL_TEST_ENABLE{.enable = true}) &&
                    w.put(a::NV4097_SET_STENCIL_FUNC{.func = gcm::CompareFunc::ALWAYS}) &&
                    w.put(a::NV4097_SET_STENCIL_OP_ZPASS{.op = gcm::StencilOp::INCR}) &&
                    w.put(a::NV4097_SET_STENCIL_MASK{.mask = 0xFF}));
    }

    uint32_t zs(uint32_t x, uint32_t y, uint32_t s = 0) {
        const uint32_t sx = t.samples >= 2 ? 2 : 1, sy = t.samples == 4 ? 2 : 1;
        const uint32_t col = x * sx + s % sx, row = y * sy + (t.samples == 4 ? s / 2 : 0);
        uint32_t v;
        EXPECT_TRUE(rsx.memory().readLocal(kZetaOffset + row * t.zpitch() + col * 4, std::as_writable_bytes(std::span(&v, 1))));
        return v;
    }
    uint32_t stencil(uint32_t x, uint32_t y, uint32_t s = 0) { return zs(x, y, s) & 0xFF; }
    uint32_t color(uint32_t x, uint32_t y, uint32_t s = 0) {
        const uint32_t sx = t.samples >= 2 ? 2 : 1, sy = t.samples == 4 ? 2 : 1;
        const uint32_t col = x * sx + s % sx, row = y * sy + (t.samples == 4 ? s / 2 : 0);
        uint32_t v;
        EXPECT_TRUE(rsx.memory().readLocal(kColorOffset + row * t.pitch() + col * t.bpp, std::as_writable_bytes(std::span(&v, 1))));
        return v;
    }
    std::vector<uint8_t> surfaceBytes() {
        std::vector<uint8_t> b(size_t{t.pitch()} * t.height * (t.samples == 4 ? 2 : 1) + size_t{t.zpitch()} * t.height * (t.samples == 4 ? 2 : 1));
        const size_t colorBytes = size_t{t.pitch()} * t.height * (t.samples == 4 ? 2 : 1);
        EXPECT_TRUE(rsx.memory().readLocal(kColorOffset, std::as_writable_bytes(std::span(b.data(), colorBytes))));
        EXPECT_TRUE(rsx.memory().readLocal(kZetaOffset, std::as_writable_bytes(std::span(b.data() + colorBytes, b.size() - colorBytes))));
        return b;
    }
};

float halfBits(uint16_t h) {  // test-side half decode (normal numbers and zero are enough here)
    if ((h & 0x7FFF) == 0) return 0.0f;
    const int e = (h >> 10) & 0x1F;
    const float m = 1.0f + static_cast<float>(h & 0x3FF) / 1024.0f;
    return (h & 0x8000 ? -1.0f : 1.0f) * std::ldexp(m, e - 15);
}

std::array<float, 8> V(float x, float y, float z = 0.0f, float w = 1.0f, float r = 1, float g = 1, float b = 1, float al = 1) {
    return {x, y, z, w, r, g, b, al};
}

// A jittered grid of triangles exactly covering NDC [-1, 1]^2, indexed, shared vertices.
void grid(uint32_t cells, uint32_t seed, std::vector<std::array<float, 8>>& v, std::vector<uint32_t>& idx) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> jitter(-0.35f, 0.35f);
    const float step = 2.0f / static_cast<float>(cells);
    for (uint32_t j = 0; j <= cells; ++j) {
        for (uint32_t i = 0; i <= cells; ++i) {
            float x = -1 + step * static_cast<float>(i), y = -1 + step * static_cast<float>(j);
            if (i > 0 && i < cells) x += jitter(rng) * step;
            if (j > 0 && j < cells) y += jitter(rng) * step;
            v.push_back(V(x, y));
        }
    }
    for (uint32_t j = 0; j < cells; ++j) {
        for (uint32_t i = 0; i < cells; ++i) {
            const uint32_t a0 = j * (cells + 1) + i, a1 = a0 + 1, b0 = a0 + cells + 1, b1 = b0 + 1;
            if ((i + j) % 2) idx.insert(idx.end(), {a0, a1, b1, a0, b1, b0});
            else idx.insert(idx.end(), {a0, a1, b0, a1, b1, b0});
        }
    }
}

}  // namespace

// Fill rule: a mesh of triangles tiling the screen covers every pixel and sample exactly once.
TEST(FillRule, MeshTilingTheScreenCoversEverySampleExactlyOnce) {
    for (uint32_t samples : {1u, 2u, 4u}) {
        Raster r;
        r.surface(97, 61, samples);  // odd sizes: partial quads and tiles
        r.clear(0, 1.0f, 0);
        r.stencilCount();
        std::vector<std::array<float, 8>> v;
        std::vector<uint32_t> idx;
        grid(13, samples, v, idx);
        r.draw(v, gcm::Primitive::TRIANGLES, idx);
        r.run();
        uint32_t wrong = 0;
        for (uint32_t y = 0; y < r.t.height; ++y)
            for (uint32_t x = 0; x < r.t.width; ++x)
                for (uint32_t s = 0; s < samples; ++s)
                    if (r.stencil(x, y, s) != 1) ++wrong;
        EXPECT_EQ(wrong, 0u) << samples << "x: samples not covered exactly once";
        EXPECT_EQ(r.rsx.counters().trianglesSetUp, idx.size() / 3);
    }
}

TEST(Occlusion, ZpassCountEqualsSamplesDrawn) {
    for (uint32_t samples : {1u, 4u}) {
        Raster r;
        r.surface(64, 64, samples);
        r.clear(0, 1.0f, 0);
        r.stencilCount();
        ASSERT_TRUE(r.w.put(a::NV4097_CLEAR_REPORT_VALUE{.type = gcm::ReportType::ZPASS_PIXEL_CNT}) &&
                    r.w.put(a::NV4097_SET_ZPASS_PIXEL_COUNT_ENABLE{.enable = true}));
        r.draw({V(-0.9f, -0.8f), V(0.7f, -0.3f), V(-0.2f, 0.85f)});
        ASSERT_TRUE(r.w.put(a::NV4097_GET_REPORT{.offset = 0x10, .type = gcm::ReportType::ZPASS_PIXEL_CNT}));
        r.run();
        uint32_t drawn = 0;
        for (uint32_t y = 0; y < 64; ++y)
            for (uint32_t x = 0; x < 64; ++x)
                for (uint32_t s = 0; s < samples; ++s) drawn += r.stencil(x, y, s);
        EXPECT_GT(drawn, 100u);
        EXPECT_EQ(r.rsx.memory().readReport(0x10).value, drawn);
    }
}

TEST(DepthBounds, TestsTheStoredDepthNotTheFragment) {
    for (bool zcull : {false, true}) {  // with ZCULL the rejected samples are rejected per 8×8 block
        Raster r(2, nullptr, RasterPath::kAuto, zcull);
        r.surface(32, 32);
        r.clear(0, 0.3f, 0);  // stored depth 0.3
        ASSERT_TRUE(r.w.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = true}) &&
                    r.w.put(a::NV4097_SET_DEPTH_FUNC{.func = gcm::CompareFunc::ALWAYS}) &&
                    r.w.put(a::NV4097_SET_DEPTH_MASK{.enable = false}) &&
                    r.w.put(a::NV4097_SET_DEPTH_BOUNDS_TEST_ENABLE{.enable = true}) &&
                    r.w.put(a::NV4097_SET_DEPTH_BOUNDS_MIN{.value = 0.2f}) && r.w.put(a::NV4097_SET_DEPTH_BOUNDS_MAX{.value = 0.4f}));
        r.stencilCount();
        // Fragment depth 0.9 (z = 0.8 in NDC): outside the bounds, but the stored 0.3 is inside.
        const auto quad = std::vector<std::array<float, 8>>{V(-1, -1, 0.8f), V(1, -1, 0.8f), V(1, 1, 0.8f),
                                                            V(-1, -1, 0.8f), V(1, 1, 0.8f), V(-1, 1, 0.8f)};
        r.draw(quad);
        r.run();
        EXPECT_EQ(r.stencil(5, 5), 1u);
        EXPECT_EQ(r.rsx.counters().rejectedDepthBounds, 0u);
        // Bounds [0.5, 1] contain the fragment's 0.9 but not the stored 0.3: everything is rejected.
        ASSERT_TRUE(r.w.put(a::NV4097_SET_DEPTH_BOUNDS_MIN{.value = 0.5f}) && r.w.put(a::NV4097_SET_DEPTH_BOUNDS_MAX{.value = 1.0f}));
        r.draw(quad);
        r.run();
        EXPECT_EQ(r.stencil(5, 5), 1u);
        const RsxCounters k = r.rsx.counters();
        EXPECT_EQ(k.rejectedDepthBounds + k.zcullRejected, 32u * 32u);
        EXPECT_EQ(k.zcullRejected, zcull ? 32u * 32u : 0u);  // the stored depth is one value: every block
    }
}

TEST(Stencil, EveryOpOnZpass) {
    struct Case {
        uint32_t op, initial, expected;
    };
    namespace so = gcm::StencilOp;
    const Case cases[] = {{so::KEEP, 5, 5},       {so::ZERO, 5, 0},        {so::REPLACE, 5, 3},     {so::INCR, 5, 6},
                          {so::INCR, 255, 255},   {so::DECR, 5, 4},        {so::DECR, 0, 0},        {so::INVERT, 5, 250},
                          {so::INCR_WRAP, 255, 0}, {so::DECR_WRAP, 0, 255}, {so::INCR_WRAP, 7, 8}, {so::DECR_WRAP, 7, 6}};
    for (const Case& c : cases) {
        Raster r;
        r.surface(8, 8);
        r.clear(0, 1.0f, c.initial);
        ASSERT_TRUE(r.w.put(a::NV4097_SET_STENCIL_TEST_ENABLE{.enable = true}) &&
                    r.w.put(a::NV4097_SET_STENCIL_FUNC{.func = gcm::CompareFunc::ALWAYS}) &&
                    r.w.put(a::NV4097_SET_STENCIL_FUNC_REF{.ref = 3}) &&
                    r.w.put(a::NV4097_SET_STENCIL_OP_ZPASS{.op = c.op}));
        r.draw({V(-1, -1), V(3, -1), V(-1, 3)});
        r.run();
        EXPECT_EQ(r.stencil(4, 4), c.expected) << "op " << std::hex << c.op << " from " << std::dec << c.initial;
    }
}

TEST(Stencil, FuncsMasksAndTwoSided) {
    namespace cf_ = gcm::CompareFunc;
    // stored 5, ref 3: (ref & mask) OP (stored & mask)
    const std::pair<uint32_t, bool> funcs[] = {{cf_::NEVER, false}, {cf_::LESS, true},     {cf_::EQUAL, false}, {cf_::LEQUAL, true},
                                               {cf_::GREATER, false}, {cf_::NOTEQUAL, true}, {cf_::GEQUAL, false}, {cf_::ALWAYS, true}};
    for (auto [func, passes] : funcs) {
        Raster r;
        r.surface(8, 8);
        r.clear(0, 1.0f, 5);
        ASSERT_TRUE(r.w.put(a::NV4097_SET_STENCIL_TEST_ENABLE{.enable = true}) && r.w.put(a::NV4097_SET_STENCIL_FUNC{.func = func}) &&
                    r.w.put(a::NV4097_SET_STENCIL_FUNC_REF{.ref = 3}) && r.w.put(a::NV4097_SET_STENCIL_FUNC_MASK{.mask = 0xFF}) &&
                    r.w.put(a::NV4097_SET_STENCIL_OP_ZPASS{.op = gcm::StencilOp::ZERO}) &&
                    r.w.put(a::NV4097_SET_STENCIL_OP_FAIL{.op = gcm::StencilOp::INCR}));
        r.draw({V(-1, -1), V(3, -1), V(-1, 3)});
        r.run();
        EXPECT_EQ(r.stencil(2, 2), passes ? 0u : 6u) << "func " << std::hex << func;
    }
    // Mask: ref 0x13 and stored 0x05 compare EQUAL under mask 0x07? 0x3 vs 0x5: no; under 0x10: 0x10 vs 0 no;
    // under 0x08: 0 vs 0: yes.
    Raster r;
    r.surface(8, 8);
    r.clear(0, 1.0f, 5);
    ASSERT_TRUE(r.w.put(a::NV4097_SET_STENCIL_TEST_ENABLE{.enable = true}) &&
                r.w.put(a::NV4097_SET_STENCIL_FUNC{.func = gcm::CompareFunc::EQUAL}) &&
                r.w.put(a::NV4097_SET_STENCIL_FUNC_REF{.ref = 0x13}) && r.w.put(a::NV4097_SET_STENCIL_FUNC_MASK{.mask = 0x08}) &&
                r.w.put(a::NV4097_SET_STENCIL_OP_ZPASS{.op = gcm::StencilOp::REPLACE}) &&
                r.w.put(a::NV4097_SET_STENCIL_MASK{.mask = 0x0F}) &&  // write mask: only the low nibble
                r.w.put(a::NV4097_SET_TWO_SIDED_STENCIL_TEST_ENABLE{.enable = true}) &&
                r.w.put(a::NV4097_SET_BACK_STENCIL_FUNC{.func = gcm::CompareFunc::NEVER}) &&
                r.w.put(a::NV4097_SET_BACK_STENCIL_OP_FAIL{.op = gcm::StencilOp::ZERO}) &&
                r.w.put(a::NV4097_SET_BACK_STENCIL_MASK{.mask = 0xFF}));
    r.draw({V(-1, -1), V(0, -1), V(-1, 0)});  // counter-clockwise in NDC: front, bottom-left
    r.draw({V(0, 0), V(0, 1), V(1, 0)});      // clockwise: back, top-right
    r.run();
    EXPECT_EQ(r.stencil(1, 6), 0x03u);  // front: REPLACE 0x13 through write mask 0x0F over 0x05
    EXPECT_EQ(r.stencil(4, 2), 0x00u);  // back: NEVER -> fail -> ZERO
    EXPECT_EQ(r.stencil(7, 7), 0x05u);  // untouched
}

TEST(Depth, FuncsAndWriteMask) {
    for (bool zcull : {false, true}) {
        Raster r(2, nullptr, RasterPath::kAuto, zcull);
        r.surface(16, 16);
        r.clear(0, 0.5f, 0);
        r.program(kFpConstant, {1, 0, 0, 1});
        ASSERT_TRUE(r.w.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = true}) &&
                    r.w.put(a::NV4097_SET_DEPTH_FUNC{.func = gcm::CompareFunc::LESS}) &&
                    r.w.put(a::NV4097_SET_DEPTH_MASK{.enable = true}));
        r.draw({V(-1, -1, 0.6f), V(3, -1, 0.6f), V(-1, 3, 0.6f)});   // depth 0.8: fails LESS 0.5
        r.draw({V(-1, -1, -0.2f), V(3, -1, -0.2f), V(-1, 3, -0.2f)});  // depth 0.4: passes, writes
        r.run();
        EXPECT_EQ(r.zs(3, 3) >> 8, static_cast<uint32_t>(std::lround(0.4 * 0xFFFFFF)));
        EXPECT_EQ(r.color(3, 3), 0xFFFF0000u);
        // The first draw's 256 samples fail LESS: per sample, or (ZCULL) per 8×8 block.
        EXPECT_EQ(r.rsx.counters().rejectedDepth + r.rsx.counters().zcullRejected, 256u);
        EXPECT_EQ(r.rsx.counters().zcullRejected, zcull ? 256u : 0u);
        ASSERT_TRUE(r.w.put(a::NV4097_SET_DEPTH_MASK{.enable = false}) && r.w.put(a::NV4097_SET_DEPTH_FUNC{.func = gcm::CompareFunc::ALWAYS}));
        r.draw({V(-1, -1, 0.9f), V(3, -1, 0.9f), V(-1, 3, 0.9f)});
        r.run();
        EXPECT_EQ(r.zs(3, 3) >> 8, static_cast<uint32_t>(std::lround(0.4 * 0xFFFFFF)));  // mask off: unchanged
    }
}

TEST(Blend, EquationsAgainstHandComputedValues) {
    struct Case {
        uint32_t eq, src, dst;
        float expected[4];
    };
    // src (0.25, 0.5, 0.75, 0.5) over dst A8R8G8B8 0x80402010 = (0.2510, 0.1255, 0.0627, 0.5020)
    const float s[4] = {0.25f, 0.5f, 0.75f, 0.5f};
    const float d[4] = {0x40 / 255.f, 0x20 / 255.f, 0x10 / 255.f, 0x80 / 255.f};
    namespace be = gcm::BlendEquation;
    namespace bf = gcm::BlendFactor;
    std::vector<Case> cases;
    auto add = [&](uint32_t eq, uint32_t sf, uint32_t df, auto f) {
        Case c{eq, sf, df, {}};
        for (int i = 0; i < 4; ++i) c.expected[i] = std::clamp(f(s[i], d[i], s[3]), 0.0f, 1.0f);
        cases.push_back(c);
    };
    add(be::FUNC_ADD, bf::ONE, bf::ONE, [](float a, float b, float) { return a + b; });
    add(be::FUNC_ADD, bf::SRC_ALPHA, bf::ONE_MINUS_SRC_ALPHA, [](float a, float b, float al) { return a * al + b * (1 - al); });
    add(be::FUNC_SUBTRACT, bf::ONE, bf::ONE, [](float a, float b, float) { return a - b; });
    add(be::FUNC_REVERSE_SUBTRACT, bf::ONE, bf::ONE, [](float a, float b, float) { return b - a; });
    add(be::MIN, bf::ONE, bf::ONE, [](float a, float b, float) { return std::min(a, b); });
    add(be::MAX, bf::ONE, bf::ONE, [](float a, float b, float) { return std::max(a, b); });
    add(be::FUNC_ADD, bf::DST_COLOR, bf::ZERO, [](float a, float b, float) { return a * b; });
    for (const Case& c : cases) {
        Raster r;
        r.surface(8, 8);
        r.clear(0x80402010, 1.0f, 0);
        r.program(kFpConstant, {s[0], s[1], s[2], s[3]});
        ASSERT_TRUE(r.w.put(a::NV4097_SET_BLEND_ENABLE{.enable = true}) &&
                    r.w.put(a::NV4097_SET_BLEND_FUNC_SFACTOR{.rgb = c.src, .alpha = c.src}) &&
                    r.w.put(a::NV4097_SET_BLEND_FUNC_DFACTOR{.rgb = c.dst, .alpha = c.dst}) &&
                    r.w.put(a::NV4097_SET_BLEND_EQUATION{.rgb = c.eq, .alpha = c.eq}));
        r.draw({V(-1, -1), V(3, -1), V(-1, 3)});
        r.run();
        const uint32_t px = r.color(2, 2);
        const float got[4] = {((px >> 16) & 0xFF) / 255.f, ((px >> 8) & 0xFF) / 255.f, (px & 0xFF) / 255.f, (px >> 24) / 255.f};
        for (int i = 0; i < 4; ++i) EXPECT_NEAR(got[i], c.expected[i], 0.6 / 255.0) << "eq " << std::hex << c.eq << " channel " << i;
    }
}

TEST(Rop, ColorMasksAndFp32Targets) {
    Raster r;
    r.surface(8, 8, 1, gcm::SurfaceColorFormat::F_W32Z32Y32X32);
    r.clear(0x00000000, 1.0f, 0);
    r.program(kFpConstant, {2.5f, -1.0f, 0.125f, 7.0f});  // FP32 keeps values outside [0, 1]
    ASSERT_TRUE(r.w.put(a::NV4097_SET_COLOR_MASK{.b = true, .g = false, .r = true, .a = true}));
    r.draw({V(-1, -1), V(3, -1), V(-1, 3)});
    r.run();
    float px[4];
    ASSERT_TRUE(r.rsx.memory().readLocal(kColorOffset + 2 * r.t.pitch() + 2 * 16, std::as_writable_bytes(std::span(px))));
    EXPECT_EQ(px[0], 2.5f);
    EXPECT_EQ(px[1], 0.0f);  // green masked
    EXPECT_EQ(px[2], 0.125f);
    EXPECT_EQ(px[3], 7.0f);
}

TEST(Kill, KilledPixelsWriteNothing) {
    Raster r;
    r.surface(16, 16);
    r.clear(0, 1.0f, 0);
    r.stencilCount();
    r.program(kFpKill, {0, 1, 0, 1});
    // varying0.x goes 0 -> 1 from left to right: the left half is killed.
    r.draw({V(-1, -1, 0, 1, 0), V(1, -1, 0, 1, 1), V(1, 1, 0, 1, 1), V(-1, -1, 0, 1, 0), V(1, 1, 0, 1, 1), V(-1, 1, 0, 1, 0)});
    r.run();
    EXPECT_EQ(r.stencil(2, 8), 0u);
    EXPECT_EQ(r.color(2, 8), 0u);
    EXPECT_EQ(r.stencil(13, 8), 1u);
    EXPECT_EQ(r.color(13, 8), 0xFF00FF00u);
    EXPECT_EQ(r.rsx.counters().rejectedKill, 16u * 8u);
}

TEST(Varyings, ArePerspectiveCorrect) {
    Raster r;
    r.surface(64, 8);
    r.clear(0, 1.0f, 0);
    r.program(kFpVarying);
    // Left edge at w = 1, right edge at w = 4: u (red) 0 -> 1 is linear in 1/w, not in screen x.
    const float w1 = 1, w2 = 4;
    r.draw({V(-w1, -w1, 0, w1, 0), V(w2, -w2, 0, w2, 1), V(w2, w2, 0, w2, 1), V(-w1, -w1, 0, w1, 0), V(w2, w2, 0, w2, 1),
            V(-w1, w1, 0, w1, 0)});
    r.run();
    for (uint32_t x : {8u, 32u, 56u}) {
        const float t = (x + 0.5f) / 64.0f;  // screen fraction
        const float expected = (t / w2) / ((1 - t) / w1 + t / w2);
        const float got = ((r.color(x, 4) >> 16) & 0xFF) / 255.0f;
        EXPECT_NEAR(got, expected, 1.0 / 255.0) << "x " << x;
    }
}

TEST(Clipping, TriangleCrossingTheNearPlane) {
    Raster r;
    r.surface(32, 32);
    r.clear(0, 1.0f, 0);
    r.stencilCount();
    // The apex lies in front of the near plane's far side (z < -w): clipping at z = -w cuts the
    // triangle at a third of the way, leaving the trapezoid y in [-1, -0.5] (NDC).
    r.draw({V(-1, -1, 0, 1), V(1, -1, 0, 1), V(0, 0.5f, -3, 1)});
    r.run();
    EXPECT_GE(r.rsx.counters().trianglesClipped, 1u);
    EXPECT_EQ(r.stencil(16, 30), 1u);
    EXPECT_EQ(r.stencil(16, 20), 0u);  // above the cut: would be covered without clipping
    uint32_t covered = 0;
    for (uint32_t y = 0; y < 32; ++y)
        for (uint32_t x = 0; x < 32; ++x) covered += r.stencil(x, y);
    EXPECT_NEAR(static_cast<double>(covered), 213.3, 12.0);  // the trapezoid's area in pixels
}

TEST(Culling, FaceAndWinding) {
    Raster r;
    r.surface(16, 16);
    r.clear(0, 1.0f, 0);
    r.stencilCount();
    ASSERT_TRUE(r.w.put(a::NV4097_SET_CULL_FACE_ENABLE{.enable = true}) && r.w.put(a::NV4097_SET_CULL_FACE{.face = gcm::CullFace::BACK}) &&
                r.w.put(a::NV4097_SET_FRONT_FACE{.face = gcm::FrontFace::CCW}));
    r.draw({V(-1, -1), V(1, -1), V(-1, 1)});  // CCW in NDC: front, kept
    r.draw({V(1, 1), V(1, -1), V(-1, 1)});    // CW: back, culled
    r.run();
    EXPECT_EQ(r.stencil(2, 13), 1u);
    EXPECT_EQ(r.stencil(13, 2), 0u);
    EXPECT_EQ(r.rsx.counters().trianglesCulled, 1u);
}

TEST(Msaa, ProgramRunsOncePerPixelDepthPerSample) {
    Raster r;
    r.surface(16, 16, 4);
    r.clear(0, 1.0f, 0);
    r.stencilCount();
    r.program(kFpConstant, {1, 1, 1, 1});
    r.draw({V(-1, -1), V(1, -1), V(-1, 1)});  // the diagonal cuts pixels: edge pixels are partly covered
    r.run();
    uint32_t partial = 0;
    for (uint32_t y = 0; y < 16; ++y) {
        for (uint32_t x = 0; x < 16; ++x) {
            uint32_t n = 0;
            for (uint32_t s = 0; s < 4; ++s) n += r.stencil(x, y, s);
            if (n > 0 && n < 4) ++partial;
            for (uint32_t s = 0; s < 4; ++s) EXPECT_EQ(r.color(x, y, s) == 0xFFFFFFFFu, r.stencil(x, y, s) == 1u);
        }
    }
    EXPECT_GE(partial, 8u);
    const RsxCounters k = r.rsx.counters();
    EXPECT_EQ(k.fragmentsShaded % 4, 0u);     // whole quads
    EXPECT_LT(k.fragmentsShaded, k.ropWrites);  // one program run per pixel, several samples written
}

TEST(Conditional, SkipsRealDraws) {
    Raster r;
    r.surface(8, 8);
    r.clear(0, 1.0f, 0);
    r.program(kFpConstant, {1, 1, 1, 1});
    ASSERT_TRUE(r.w.put(a::NV4097_SET_RENDER_ENABLE{.mode = gcm::RenderEnableMode::conditional, .report = 0x80}));
    r.draw({V(-1, -1), V(3, -1), V(-1, 3)});
    ASSERT_TRUE(r.w.put(a::NV4097_SET_COLOR_CLEAR_VALUE{.b = 9}) && r.w.put(a::NV4097_CLEAR_SURFACE{.b = true}));
    r.run();
    EXPECT_EQ(r.color(3, 3), 0u);  // report 0x80 is zero: neither the draw nor the clear ran
    EXPECT_EQ(r.rsx.counters().drawsSkipped, 1u);
    EXPECT_EQ(r.rsx.counters().clearsSkipped, 1u);
}

TEST(Clear, HonoursMasksAndScissor) {
    Raster r;
    r.surface(16, 16);
    r.clear(0x11223344, 0.25f, 7);
    ASSERT_TRUE(r.w.put(a::NV4097_SET_SCISSOR_HORIZONTAL{.x = 4, .width = 4}) && r.w.put(a::NV4097_SET_SCISSOR_VERTICAL{.y = 0, .height = 16}));
    r.clear(0xAABBCCDD, 1.0f, 9, 0x10 | 0x80 | 0x2);  // R and A, stencil only
    r.run();
    EXPECT_EQ(r.color(1, 1), 0x11223344u);
    EXPECT_EQ(r.color(5, 1), 0xAABB3344u);
    EXPECT_EQ(r.stencil(5, 1), 9u);
    EXPECT_EQ(r.zs(5, 1) >> 8, static_cast<uint32_t>(std::lround(0.25 * 0xFFFFFF)));
    EXPECT_EQ(r.stencil(9, 1), 7u);
}

TEST(Threads, OneAndManyRasterThreadsGiveIdenticalBits) {
    std::vector<uint8_t> reference;
    for (uint32_t threads : {1u, 2u, 4u}) {
        Raster r(threads);
        r.surface(300, 200, 2);
        r.clear(0x00000000, 1.0f, 0);
        r.program(kFpVarying);
        ASSERT_TRUE(r.w.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = true}) &&
                    r.w.put(a::NV4097_SET_DEPTH_FUNC{.func = gcm::CompareFunc::LEQUAL}) &&
                    r.w.put(a::NV4097_SET_BLEND_ENABLE{.enable = true}) &&
                    r.w.put(a::NV4097_SET_BLEND_FUNC_SFACTOR{.rgb = gcm::BlendFactor::SRC_ALPHA, .alpha = gcm::BlendFactor::ONE}) &&
                    r.w.put(a::NV4097_SET_BLEND_FUNC_DFACTOR{.rgb = gcm::BlendFactor::ONE_MINUS_SRC_ALPHA, .alpha = gcm::BlendFactor::ONE}));
        r.stencilCount();
        std::mt19937 rng(7);
        std::uniform_real_distribution<float> u(-1.2f, 1.2f), c(0, 1);
        std::vector<std::array<float, 8>> v;
        for (int i = 0; i < 600; ++i) v.push_back(V(u(rng), u(rng), u(rng) * 0.8f, 1, c(rng), c(rng), c(rng), c(rng)));
        r.draw(v);
        r.run();
        const auto bytes = r.surfaceBytes();
        if (reference.empty()) reference = bytes;
        else EXPECT_TRUE(bytes == reference) << threads << " raster threads changed the image";
    }
}

TEST(RasterFaults, UnregisteredProgramAndBadSurface) {
    Raster r;
    r.surface(8, 8);
    ASSERT_TRUE(r.w.put(a::NV4097_SET_TRANSFORM_PROGRAM_START{.slot = 9}) && emitVertexArray(r.w) && emitDraw(r.w));
    r.kick();
    ASSERT_EQ(r.finish(), WaitResult::kFaulted);
    EXPECT_NE(r.rsx.fault()->message.find("no vertex program is registered at slot 9"), std::string::npos);

    Raster s;
    s.surface(8, 8);
    ASSERT_TRUE(s.w.put(a::NV4097_SET_SURFACE_COLOR_AOFFSET{.offset = (16u << 20) - 64}));
    s.program(kFpConstant, {1, 1, 1, 1});
    s.draw({V(-1, -1), V(3, -1), V(-1, 3)});
    s.kick();
    ASSERT_EQ(s.finish(), WaitResult::kFaulted);
    EXPECT_NE(s.rsx.fault()->message.find("colour target 0"), std::string::npos) << s.rsx.fault()->message;
}

// ---- textures through the pipeline, render to texture, golden images ---------------------------

namespace {

constexpr uint32_t kTextureOffset = 0xD00000, kResolveOffset = 0xE00000;

// Cube: attr0 position, attr1 normal, attr2 uv; constants 0..3 MVP rows, 4..6 model rotation rows.
void vpCube(const VertexIn& in, const float* c, VertexOut& out) {
    const float* p = in.attr[0];
    for (int r = 0; r < 4; ++r) out.position[r] = c[r * 4] * p[0] + c[r * 4 + 1] * p[1] + c[r * 4 + 2] * p[2] + c[r * 4 + 3];
    for (int r = 0; r < 3; ++r)
        out.varyings[0][r] = c[16 + r * 4] * in.attr[1][0] + c[16 + r * 4 + 1] * in.attr[1][1] + c[16 + r * 4 + 2] * in.attr[1][2];
    out.varyings[0][3] = 0;
    std::memcpy(out.varyings[1], in.attr[2], sizeof out.varyings[1]);
}
// texture(uv) · (0.25 + 0.75 · max(0, n·l))
void fpLitTextured(FragmentQuad& q) {
    float tex[4][4];
    quadSample(q, 0, q.varyings[1][0], q.varyings[1][1], tex);
    const float l[3] = {0.4f, 0.6f, 0.69f};
    for (int p = 0; p < 4; ++p) {
        const float nl = q.varyings[0][0][p] * l[0] + q.varyings[0][1][p] * l[1] + q.varyings[0][2][p] * l[2];
        const float k = 0.25f + 0.75f * std::max(0.0f, nl);
        for (int c = 0; c < 3; ++c) q.color[0][c][p] = tex[p][c] * k;
        q.color[0][3][p] = 1;
    }
}
// texture(varying 0) unchanged.
void fpTextured(FragmentQuad& q) {
    float tex[4][4];
    quadSample(q, 0, q.varyings[0][0], q.varyings[0][1], tex);
    for (int p = 0; p < 4; ++p)
        for (int c = 0; c < 4; ++c) q.color[0][c][p] = tex[p][c];
}

void registerTexturePrograms() {
    static bool done = [] {
        programs().addVertex(1, {"cube", vpCube, 2});
        programs().addFragment(10, {"lit textured", fpLitTextured, 2, false});
        programs().addFragment(11, {"textured", fpTextured, 1, false});
        return true;
    }();
    (void)done;
}

void bindTexture(Raster& r, uint32_t offset, uint32_t w, uint32_t h, bool linear) {
    ASSERT_TRUE(r.w.put(a::NV4097_SET_TEXTURE_OFFSET{.offset = offset}, 0) &&
                r.w.put(a::NV4097_SET_TEXTURE_FORMAT{.location = gcm::LocationPlus1::LOCAL, .dimension = 2,
                                                     .format = gcm::TextureFormat::A8R8G8B8, .linear = true,
                                                     .format_bit7 = true, .mipmap = 1}, 0) &&
                r.w.put(a::NV4097_SET_TEXTURE_ADDRESS{.wrap_s = gcm::TextureWrap::WRAP, .wrap_t = gcm::TextureWrap::WRAP,
                                                      .wrap_r = gcm::TextureWrap::WRAP}, 0) &&
                r.w.put(a::NV4097_SET_TEXTURE_CONTROL0{.max_lod = 12 * 256, .enable = true}, 0) &&
                r.w.put(a::NV4097_SET_TEXTURE_FILTER{.min = linear ? gcm::TextureMinFilter::LINEAR : gcm::TextureMinFilter::NEAREST,
                                                     .mag = linear ? gcm::TextureMagFilter::LINEAR : gcm::TextureMagFilter::NEAREST}, 0) &&
                r.w.put(a::NV4097_SET_TEXTURE_IMAGE_RECT{.height = h, .width = w}, 0) &&
                r.w.put(a::NV4097_SET_TEXTURE_CONTROL3{.pitch = w * 4, .depth = 1}, 0));
}

cf::test::Rgba8Image readArgb(Raster& r, uint32_t offset, uint32_t w, uint32_t h, uint32_t pitch) {
    cf::test::Rgba8Image img;
    img.width = w;
    img.height = h;
    img.rgba.resize(size_t{w} * h * 4);
    for (uint32_t y = 0; y < h; ++y) {
        for (uint32_t x = 0; x < w; ++x) {
            uint32_t v;
            EXPECT_TRUE(r.rsx.memory().readLocal(offset + y * pitch + x * 4, std::as_writable_bytes(std::span(&v, 1))));
            uint8_t* o = &img.rgba[(size_t{y} * w + x) * 4];
            o[0] = static_cast<uint8_t>(v >> 16), o[1] = static_cast<uint8_t>(v >> 8), o[2] = static_cast<uint8_t>(v), o[3] = static_cast<uint8_t>(v >> 24);
        }
    }
    return img;
}

}  // namespace

TEST(RenderToTexture, ASurfaceIsSampledByTheNextDraw) {
    registerTexturePrograms();
    Raster r;
    // Pass 1: a 16×16 target at kTextureOffset, left half red, right half blue.
    r.surface(16, 16);
    ASSERT_TRUE(r.w.put(a::NV4097_SET_SURFACE_COLOR_AOFFSET{.offset = kTextureOffset}));
    r.clear(0xFF0000FF, 1.0f, 0);  // blue
    r.program(kFpConstant, {1, 0, 0, 1});
    r.draw({V(-1, -1), V(0, -1), V(0, 1), V(-1, -1), V(0, 1), V(-1, 1)});
    // Pass 2: sample it (nearest) into the main target, uv from varying 0.
    r.surface(16, 16);
    r.clear(0, 1.0f, 0);
    bindTexture(r, kTextureOffset, 16, 16, false);
    r.program(11);
    r.draw({V(-1, -1, 0, 1, 0, 1), V(1, -1, 0, 1, 1, 1), V(1, 1, 0, 1, 1, 0), V(-1, -1, 0, 1, 0, 1), V(1, 1, 0, 1, 1, 0),
            V(-1, 1, 0, 1, 0, 0)});
    r.run();
    EXPECT_EQ(r.color(3, 8), 0xFFFF0000u);
    EXPECT_EQ(r.color(12, 8), 0xFF0000FFu);
    EXPECT_GT(r.rsx.counters().textureTaps, 0u);
}

TEST(Golden, LitTexturedCube) {
    registerTexturePrograms();
    Raster r;
    constexpr uint32_t kSize = 96;
    r.surface(kSize, kSize);
    r.clear(0xFF202830, 1.0f, 0);
    // A 32×32 checker texture.
    std::vector<uint32_t> tex(32 * 32);
    for (uint32_t y = 0; y < 32; ++y)
        for (uint32_t x = 0; x < 32; ++x) tex[y * 32 + x] = ((x / 4 + y / 4) & 1) ? 0xFFE0C040u : 0xFF3060C0u;
    ASSERT_TRUE(r.rsx.memory().writeLocal(kTextureOffset, std::as_bytes(std::span(tex))));
    bindTexture(r, kTextureOffset, 32, 32, true);
    // Cube: 6 faces × 4 vertices {pos3, normal3, uv2}.
    std::vector<float> v;
    const float faces[6][3][3] = {{{1, 0, 0}, {0, 1, 0}, {0, 0, -1}}, {{-1, 0, 0}, {0, 1, 0}, {0, 0, 1}},
                                  {{0, 1, 0}, {0, 0, 1}, {1, 0, 0}},  {{0, -1, 0}, {0, 0, -1}, {1, 0, 0}},
                                  {{0, 0, 1}, {0, 1, 0}, {1, 0, 0}},  {{0, 0, -1}, {0, 1, 0}, {-1, 0, 0}}};
    std::vector<uint32_t> idx;
    for (uint32_t f = 0; f < 6; ++f) {
        const auto& n = faces[f][0];
        const auto& up = faces[f][1];
        const auto& right = faces[f][2];
        for (int k = 0; k < 4; ++k) {
            const float su = (k == 1 || k == 2) ? 1.f : -1.f, sv = (k >= 2) ? 1.f : -1.f;
            for (int c = 0; c < 3; ++c) v.push_back(n[c] + su * right[c] + sv * up[c]);
            for (int c = 0; c < 3; ++c) v.push_back(n[c]);
            v.push_back(su * 0.5f + 0.5f);
            v.push_back(0.5f - sv * 0.5f);
        }
        idx.insert(idx.end(), {f * 4, f * 4 + 1, f * 4 + 2, f * 4, f * 4 + 2, f * 4 + 3});
    }
    const uint32_t vb = kVertexOffset, ib = kVertexOffset + 0x10000;
    ASSERT_TRUE(r.rsx.memory().writeLocal(vb, std::as_bytes(std::span(v))));
    ASSERT_TRUE(r.rsx.memory().writeLocal(ib, std::as_bytes(std::span(idx))));
    // MVP = perspective(60°, 1, 1, 10) · translate(0, 0, -4) · rotateY(35°) · rotateX(25°).
    const float ay = 35 * 3.14159265f / 180, ax = 25 * 3.14159265f / 180;
    const float Ry[9] = {std::cos(ay), 0, std::sin(ay), 0, 1, 0, -std::sin(ay), 0, std::cos(ay)};
    const float Rx[9] = {1, 0, 0, 0, std::cos(ax), -std::sin(ax), 0, std::sin(ax), std::cos(ax)};
    float R[9];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) R[i * 3 + j] = Ry[i * 3] * Rx[j] + Ry[i * 3 + 1] * Rx[3 + j] + Ry[i * 3 + 2] * Rx[6 + j];
    const float f = 1 / std::tan(30 * 3.14159265f / 180), n = 1, fa = 10;
    const float P[16] = {f, 0, 0, 0, 0, f, 0, 0, 0, 0, (fa + n) / (n - fa), 2 * fa * n / (n - fa), 0, 0, -1, 0};
    const float M[16] = {R[0], R[1], R[2], 0, R[3], R[4], R[5], 0, R[6], R[7], R[8], -4, 0, 0, 0, 1};
    float c[28] = {};
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j)
            for (int k = 0; k < 4; ++k) c[i * 4 + j] += P[i * 4 + k] * M[k * 4 + j];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) c[16 + i * 4 + j] = R[i * 3 + j];
    ASSERT_TRUE(gcm::setTransformConstants(r.w, 0, std::span<const float>(c, 28)) &&
                r.w.put(a::NV4097_SET_TRANSFORM_PROGRAM_START{.slot = 1}) &&
                r.w.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = true}) && r.w.put(a::NV4097_SET_CULL_FACE_ENABLE{.enable = true}));
    const uint32_t sizes[3] = {3, 3, 2}, offs[3] = {0, 12, 24};
    for (uint32_t i = 0; i < 3; ++i)
        ASSERT_TRUE(r.w.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = sizes[i], .stride = 32}, i) &&
                    r.w.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = vb + offs[i]}, i));
    r.program(10);
    ASSERT_TRUE(r.w.put(a::NV4097_SET_INDEX_ARRAY_ADDRESS{.offset = ib}) &&
                r.w.put(a::NV4097_SET_INDEX_ARRAY_DMA{.location = gcm::Location::LOCAL, .type = gcm::IndexType::U32}) &&
                r.w.put(a::NV4097_SET_BEGIN_END{.primitive = gcm::Primitive::TRIANGLES}) &&
                r.w.put(a::NV4097_DRAW_INDEX_ARRAY{.first = 0, .count = 36}) &&
                r.w.put(a::NV4097_SET_BEGIN_END{.primitive = gcm::Primitive::END}));
    r.run();
    EXPECT_EQ(r.rsx.counters().trianglesCulled, 6u);  // the three faces turned away
    const std::string why = cf::test::checkGolden("lit_cube", readArgb(r, kColorOffset, kSize, kSize, r.t.pitch()), 2);
    EXPECT_TRUE(why.empty()) << why;
}

TEST(Golden, MsaaEdgeResolvedByTheBlit) {
    Raster r;
    r.surface(32, 32, 4);
    r.clear(0xFF000000, 1.0f, 0);
    r.program(kFpConstant, {1, 1, 1, 1});
    r.draw({V(-0.9f, -1), V(1, -0.6f), V(-0.2f, 0.95f)});
    // NV3089: 2:1 bilinear in both axes over the 2×2 super-sampled layout = the 4-sample average.
    ASSERT_TRUE(r.w.put(a::NV3089_SET_CONTEXT_DMA_IMAGE{.handle = gcm::ContextDma::MEMORY_FRAME_BUFFER}) &&
                r.w.put(a::NV3089_SET_CONTEXT_SURFACE{.handle = gcm::ContextSurface::SURFACE2D}) &&
                r.w.put(a::NV3062_SET_CONTEXT_DMA_IMAGE_DESTIN{.handle = gcm::ContextDma::MEMORY_FRAME_BUFFER}) &&
                r.w.put(a::NV3062_SET_COLOR_FORMAT{.format = gcm::Surface2dFormat::A8R8G8B8}) &&
                r.w.put(a::NV3062_SET_PITCH{.source = 64 * 4, .destin = 32 * 4}) &&
                r.w.put(a::NV3062_SET_OFFSET_DESTIN{.offset = kResolveOffset}) &&
                r.w.put(a::NV3089_SET_COLOR_FORMAT{.format = gcm::TransferScaleFormat::A8R8G8B8}) &&
                r.w.put(a::NV3089_SET_OPERATION{.operation = gcm::TransferOperation::SRCCOPY}) &&
                r.w.put(a::NV3089_CLIP_POINT{.x = 0, .y = 0}) && r.w.put(a::NV3089_CLIP_SIZE{.width = 32, .height = 32}) &&
                r.w.put(a::NV3089_IMAGE_OUT_POINT{.x = 0, .y = 0}) && r.w.put(a::NV3089_IMAGE_OUT_SIZE{.width = 32, .height = 32}) &&
                r.w.put(a::NV3089_DS_DX{.ratio = 2u << 20}) && r.w.put(a::NV3089_DT_DY{.ratio = 2u << 20}) &&
                r.w.put(a::NV3089_IMAGE_IN_SIZE{.width = 64, .height = 64}) &&
                r.w.put(a::NV3089_IMAGE_IN_FORMAT{.pitch = 64 * 4, .origin = gcm::TransferOrigin::CORNER,
                                                  .interpolator = gcm::TransferInterpolator::FOH}) &&
                r.w.put(a::NV3089_IMAGE_IN_OFFSET{.offset = kColorOffset}) && r.w.put(a::NV3089_IMAGE_IN{.x = 0, .y = 0}));
    r.run();
    EXPECT_EQ(r.rsx.counters().blits, 1u);
    const auto img = readArgb(r, kResolveOffset, 32, 32, 32 * 4);
    // Edge pixels hold intermediate coverage values (0, 1/4, 1/2, 3/4, 1 of white).
    std::set<uint8_t> levels;
    for (size_t p = 0; p < img.rgba.size(); p += 4) levels.insert(img.rgba[p]);
    EXPECT_GE(levels.size(), 4u);
    const std::string why = cf::test::checkGolden("msaa_edge", img, 2);
    EXPECT_TRUE(why.empty()) << why;
}

TEST(Depth, EveryFunc) {
    namespace cfn = gcm::CompareFunc;
    // stored 0.5, fragment 0.25 / 0.5 / 0.75: which pass?
    const std::pair<uint32_t, std::array<bool, 3>> funcs[] = {
        {cfn::NEVER, {false, false, false}}, {cfn::LESS, {true, false, false}},    {cfn::EQUAL, {false, true, false}},
        {cfn::LEQUAL, {true, true, false}},  {cfn::GREATER, {false, false, true}}, {cfn::NOTEQUAL, {true, false, true}},
        {cfn::GEQUAL, {false, true, true}},  {cfn::ALWAYS, {true, true, true}}};
    const float ndc[3] = {-0.5f, 0.0f, 0.5f};  // window depth 0.25, 0.5, 0.75
    for (const auto& [func, expect] : funcs) {
        for (int i = 0; i < 3; ++i) {
            Raster r;
            r.surface(8, 8);
            r.clear(0, 0.5f, 0);
            r.stencilCount();
            ASSERT_TRUE(r.w.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = true}) && r.w.put(a::NV4097_SET_DEPTH_FUNC{.func = func}) &&
                        r.w.put(a::NV4097_SET_DEPTH_MASK{.enable = false}));
            r.draw({V(-1, -1, ndc[i]), V(3, -1, ndc[i]), V(-1, 3, ndc[i])});
            r.run();
            EXPECT_EQ(r.stencil(3, 3), expect[i] ? 1u : 0u) << "func " << std::hex << func << " fragment " << std::dec << i;
        }
    }
}

TEST(Rop, FourTargetsWithPerTargetMasksAndFp16) {
    // The MRT program writes target t = (t+1)/4 in every channel.
    static const bool registered = [] {
        programs().addFragment(12, {"mrt", [](FragmentQuad& q) {
                                        for (int t = 0; t < 4; ++t)
                                            for (int c = 0; c < 4; ++c)
                                                for (int p = 0; p < 4; ++p) q.color[t][c][p] = static_cast<float>(t + 1) / 4.0f;
                                    }, 0, false});
        return true;
    }();
    (void)registered;
    Raster r;
    r.surface(8, 8, 1, gcm::SurfaceColorFormat::F_W16Z16Y16X16);
    r.t.bpp = 8;
    const uint32_t pitch = 8 * 8, base[4] = {kColorOffset, kColorOffset + 0x1000, kColorOffset + 0x2000, kColorOffset + 0x3000};
    ASSERT_TRUE(r.w.put(a::NV4097_SET_SURFACE_COLOR_TARGET{.target = gcm::SurfaceTarget::TARGET_MRT3}) &&
                r.w.put(a::NV4097_SET_SURFACE_PITCH_A{.pitch = pitch}) &&
                r.w.put(a::NV4097_SET_SURFACE_COLOR_BOFFSET{.offset = base[1]}) && r.w.put(a::NV4097_SET_SURFACE_PITCH_B{.pitch = pitch}) &&
                r.w.put(a::NV4097_SET_SURFACE_COLOR_COFFSET{.offset = base[2]}) && r.w.put(a::NV4097_SET_SURFACE_PITCH_C{.pitch = pitch}) &&
                r.w.put(a::NV4097_SET_SURFACE_COLOR_DOFFSET{.offset = base[3]}) && r.w.put(a::NV4097_SET_SURFACE_PITCH_D{.pitch = pitch}));
    r.clear(0, 1.0f, 0);
    // Target 1 writes only R, target 2 only A, target 3 nothing.
    ASSERT_TRUE(r.w.put(a::NV4097_SET_COLOR_MASK_MRT{.mrt1_r = true, .mrt2_a = true}));
    r.program(12);
    r.draw({V(-1, -1), V(3, -1), V(-1, 3)});
    r.run();
    auto rgba = [&](uint32_t t) {
        uint16_t h[4];
        EXPECT_TRUE(r.rsx.memory().readLocal(base[t] + 2 * pitch + 2 * 8, std::as_writable_bytes(std::span(h))));
        return std::array<float, 4>{halfBits(h[0]), halfBits(h[1]), halfBits(h[2]), halfBits(h[3])};
    };
    EXPECT_EQ(rgba(0), (std::array<float, 4>{0.25f, 0.25f, 0.25f, 0.25f}));
    EXPECT_EQ(rgba(1), (std::array<float, 4>{0.5f, 0, 0, 0}));
    EXPECT_EQ(rgba(2), (std::array<float, 4>{0, 0, 0, 0.75f}));
    EXPECT_EQ(rgba(3), (std::array<float, 4>{0, 0, 0, 0}));
}

TEST(Scissor, LimitsDraws) {
    Raster r;
    r.surface(16, 16);
    r.clear(0, 1.0f, 0);
    r.stencilCount();
    ASSERT_TRUE(r.w.put(a::NV4097_SET_SCISSOR_HORIZONTAL{.x = 3, .width = 5}) && r.w.put(a::NV4097_SET_SCISSOR_VERTICAL{.y = 2, .height = 4}));
    r.draw({V(-1, -1), V(3, -1), V(-1, 3)});
    r.run();
    uint32_t covered = 0;
    for (uint32_t y = 0; y < 16; ++y)
        for (uint32_t x = 0; x < 16; ++x) covered += r.stencil(x, y);
    EXPECT_EQ(covered, 20u);
    EXPECT_EQ(r.stencil(3, 2), 1u);
    EXPECT_EQ(r.stencil(8, 2), 0u);
}

TEST(FillRule, StripsAndFansCoverExactlyOnce) {
    for (uint32_t prim : {gcm::Primitive::TRIANGLE_STRIP, gcm::Primitive::TRIANGLE_FAN, gcm::Primitive::QUADS}) {
        Raster r;
        r.surface(40, 24, 2);
        r.clear(0, 1.0f, 0);
        r.stencilCount();
        std::vector<std::array<float, 8>> v;
        if (prim == gcm::Primitive::TRIANGLE_STRIP) {
            for (int i = 0; i <= 8; ++i) {
                const float x = -1 + 0.25f * static_cast<float>(i) + (i % 8 ? 0.03f * static_cast<float>(i % 3) : 0.0f);
                v.push_back(V(x, -1));
                v.push_back(V(x, 1));
            }
        } else if (prim == gcm::Primitive::TRIANGLE_FAN) {
            v.push_back(V(0.1f, -0.2f));
            const float ring[][2] = {{-1, -1}, {0, -1}, {1, -1}, {1, 0}, {1, 1}, {0, 1}, {-1, 1}, {-1, 0}, {-1, -1}};
            for (const auto& p : ring) v.push_back(V(p[0], p[1]));
        } else {
            for (int j = 0; j < 2; ++j)
                for (int i = 0; i < 2; ++i) {
                    const float x0 = -1 + static_cast<float>(i), y0 = -1 + static_cast<float>(j);
                    v.insert(v.end(), {V(x0, y0), V(x0 + 1, y0), V(x0 + 1, y0 + 1), V(x0, y0 + 1)});
                }
        }
        r.draw(v, prim);
        r.run();
        uint32_t wrong = 0;
        for (uint32_t y = 0; y < 24; ++y)
            for (uint32_t x = 0; x < 40; ++x)
                for (uint32_t s = 0; s < 2; ++s) wrong += r.stencil(x, y, s) != 1;
        EXPECT_EQ(wrong, 0u) << "primitive " << prim;
    }
}

TEST(Counters, PerDrawCountersSumToTheTotals) {
    struct PerDraw : RsxObserver {
        std::vector<DrawCounters> draws;
        void onDraw(const DrawCounters& d) override { draws.push_back(d); }
    } log;
    Raster r(2, &log);
    r.surface(32, 32);
    r.clear(0, 1.0f, 0);
    r.program(kFpConstant, {1, 1, 1, 1});
    ASSERT_TRUE(r.w.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = true}));
    r.draw({V(-1, -1, 0.5f), V(1, -1, 0.5f), V(-1, 1, 0.5f)});
    r.draw({V(-1, -1, 0.0f), V(3, -1, 0.0f), V(-1, 3, 0.0f)});
    r.run();
    ASSERT_EQ(log.draws.size(), 2u);
    EXPECT_EQ(log.draws[0].sequence, 0u);
    EXPECT_EQ(log.draws[1].sequence, 1u);
    const RsxCounters k = r.rsx.counters();
    EXPECT_EQ(log.draws[0].samplesPassed + log.draws[1].samplesPassed, k.samplesPassed);
    EXPECT_EQ(log.draws[0].ropWrites + log.draws[1].ropWrites, k.ropWrites);
    EXPECT_EQ(log.draws[1].samplesTested, 32u * 32u);
    EXPECT_EQ(log.draws[1].samplesPassed, 32u * 32u);  // nearer than the first everywhere
    EXPECT_GT(log.draws[0].gpuCycles, 0u);
    // Every counter the observer sees and the RSX sums from the rasterizer's draws (counters.inc)
    // adds up, whichever it is.
    const DrawCounters sum = log.draws[0] + log.draws[1];
#define CF_COUNTER(Type, name, key, Draw, Observed, Rsx, Pass, doc) \
    CF_COUNTER_IF_##Observed(CF_COUNTER_IF_SUM_##Rsx(EXPECT_EQ(sum.name, k.name) << #name;))
#include "gpu_emu/counters.inc"
#undef CF_COUNTER
    EXPECT_GT(sum.ropWrites, 0u);
}

// ---- the SIMD path for the common state against the general path -------------------------------

// The rasterizer takes a SIMD path for 8-bit targets with no blend or the additive or alpha
// blend (stencil and depth bounds included); RasterPath::kGeneralOnly sends the same draw down
// the general per-sample path. Both must write the same bits and count the same.
TEST(FastPath, AgreesWithTheGeneralPath) {
    struct Case {
        const char* name;
        uint32_t samples, depthFunc, program, blend;  // blend: 0 off, 1 additive, 2 alpha
        bool depthTest, depthWrite;
        uint32_t colorMask;
        uint32_t stencil = 0;  // 0 off, 1 one-sided, 2 two-sided (ops that change the value)
        bool bounds = false;   // depth bounds [0.3, 0.8]
    };
    const Case cases[] = {
        {"1x LESS", 1, gcm::CompareFunc::LESS, kFpVarying, 0, true, true, 0x01010101},
        {"2x LEQUAL", 2, gcm::CompareFunc::LEQUAL, kFpVarying, 0, true, true, 0x01010101},
        {"4x GREATER no write", 4, gcm::CompareFunc::GREATER, kFpVarying, 0, true, false, 0x01010101},
        {"2x kill", 2, gcm::CompareFunc::LESS, kFpKill, 0, true, true, 0x01010101},
        {"1x additive, no depth", 1, gcm::CompareFunc::LESS, kFpVarying, 1, false, true, 0x01010101},
        {"2x alpha", 2, gcm::CompareFunc::LEQUAL, kFpVarying, 2, true, true, 0x01010101},
        {"4x partial mask", 4, gcm::CompareFunc::NOTEQUAL, kFpVarying, 0, true, true, 0x01000100},
        {"2x depth only", 2, gcm::CompareFunc::LESS, 0, 0, true, true, 0x01010101},
        {"1x stencil", 1, gcm::CompareFunc::LESS, kFpVarying, 0, true, true, 0x01010101, 1},
        {"2x two-sided stencil, bounds, additive", 2, gcm::CompareFunc::LEQUAL, kFpVarying, 1, true, false, 0x01010101, 2, true},
        {"4x bounds, no depth test", 4, gcm::CompareFunc::LESS, kFpVarying, 0, false, true, 0x01010101, 0, true},
        {"2x stencil, kill", 2, gcm::CompareFunc::GEQUAL, kFpKill, 2, true, true, 0x01010101, 2},
        {"2x stencil mark, null program", 2, gcm::CompareFunc::GEQUAL, 0, 0, true, false, 0x01010101, 1, true},
    };
    for (const Case& c : cases) {
        std::vector<uint8_t> image[2];
        RsxCounters counters[2];
        for (int general = 0; general < 2; ++general) {
            Raster r(2, nullptr, general ? RasterPath::kGeneralOnly : RasterPath::kAuto);
            r.surface(77, 45, c.samples);  // odd sizes: quads on the surface's last column and row
            r.clear(0x20406080, 0.75f, 0x5A);
            r.program(c.program, {0.25f, 0.5f, 0.75f, 1.0f});
            namespace bf = gcm::BlendFactor;
            const uint32_t src = c.blend == 2 ? bf::SRC_ALPHA : bf::ONE, dst = c.blend == 2 ? bf::ONE_MINUS_SRC_ALPHA : bf::ONE;
            ASSERT_TRUE(r.w.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = c.depthTest}) &&
                        r.w.put(a::NV4097_SET_DEPTH_FUNC{.func = c.depthFunc}) &&
                        r.w.put(a::NV4097_SET_DEPTH_MASK{.enable = c.depthWrite}) &&
                        r.w.put(a::NV4097_SET_BLEND_ENABLE{.enable = c.blend != 0}) &&
                        r.w.put(a::NV4097_SET_BLEND_FUNC_SFACTOR{.rgb = src, .alpha = src}) &&
                        r.w.put(a::NV4097_SET_BLEND_FUNC_DFACTOR{.rgb = dst, .alpha = dst}) &&
                        r.w.putRaw(Method::NV4097_SET_COLOR_MASK, 0, c.colorMask));
            if (c.stencil) {
                namespace so = gcm::StencilOp;
                ASSERT_TRUE(r.w.put(a::NV4097_SET_STENCIL_TEST_ENABLE{.enable = true}) &&
                            r.w.put(a::NV4097_SET_STENCIL_FUNC{.func = gcm::CompareFunc::LEQUAL}) &&
                            r.w.put(a::NV4097_SET_STENCIL_FUNC_REF{.ref = 0x58}) && r.w.put(a::NV4097_SET_STENCIL_FUNC_MASK{.mask = 0xFC}) &&
                            r.w.put(a::NV4097_SET_STENCIL_MASK{.mask = 0x7F}) && r.w.put(a::NV4097_SET_STENCIL_OP_FAIL{.op = so::INVERT}) &&
                            r.w.put(a::NV4097_SET_STENCIL_OP_ZFAIL{.op = so::DECR}) && r.w.put(a::NV4097_SET_STENCIL_OP_ZPASS{.op = so::INCR}) &&
                            r.w.put(a::NV4097_SET_TWO_SIDED_STENCIL_TEST_ENABLE{.enable = c.stencil == 2}) &&
                            r.w.put(a::NV4097_SET_BACK_STENCIL_FUNC{.func = gcm::CompareFunc::NOTEQUAL}) &&
                            r.w.put(a::NV4097_SET_BACK_STENCIL_FUNC_REF{.ref = 0x5A}) &&
                            r.w.put(a::NV4097_SET_BACK_STENCIL_FUNC_MASK{.mask = 0xFF}) && r.w.put(a::NV4097_SET_BACK_STENCIL_MASK{.mask = 0xFF}) &&
                            r.w.put(a::NV4097_SET_BACK_STENCIL_OP_FAIL{.op = so::KEEP}) &&
                            r.w.put(a::NV4097_SET_BACK_STENCIL_OP_ZFAIL{.op = so::INCR_WRAP}) &&
                            r.w.put(a::NV4097_SET_BACK_STENCIL_OP_ZPASS{.op = so::REPLACE}));
            }
            if (c.bounds) {
                ASSERT_TRUE(r.w.put(a::NV4097_SET_DEPTH_BOUNDS_TEST_ENABLE{.enable = true}) &&
                            r.w.put(a::NV4097_SET_DEPTH_BOUNDS_MIN{.value = 0.3f}) && r.w.put(a::NV4097_SET_DEPTH_BOUNDS_MAX{.value = 0.8f}));
            }
            std::mt19937 rng(11);
            std::uniform_real_distribution<float> u(-1.3f, 1.3f), z(-0.9f, 0.9f), col(-0.2f, 1.2f), small(-0.08f, 0.08f);
            std::vector<std::array<float, 8>> v;
            for (int i = 0; i < 150; ++i) {  // large, small and sliver triangles, perspective w
                const float cx = u(rng), cy = u(rng), cz = z(rng);
                for (int k = 0; k < 3; ++k) {
                    const float w = 0.6f + 0.8f * col(rng);
                    const float dx = i % 3 == 0 ? u(rng) : small(rng), dy = i % 3 == 0 ? u(rng) : small(rng);
                    v.push_back(V((cx + dx) * w, (cy + dy) * w, (cz + small(rng)) * w, w, col(rng), col(rng), col(rng), col(rng)));
                }
            }
            r.draw(v);
            r.draw(v);  // again, over what the first wrote (stencil, depth, ZCULL blocks)
            r.run();
            image[general] = r.surfaceBytes();
            counters[general] = r.rsx.counters();
        }
        EXPECT_TRUE(image[0] == image[1]) << c.name << ": the SIMD path wrote different bits";
        const RsxCounters& f = counters[0];
        const RsxCounters& gp = counters[1];
        EXPECT_EQ(f.samplesTested, gp.samplesTested) << c.name;
        EXPECT_EQ(f.samplesPassed, gp.samplesPassed) << c.name;
        EXPECT_EQ(f.rejectedDepth, gp.rejectedDepth) << c.name;
        EXPECT_EQ(f.rejectedKill, gp.rejectedKill) << c.name;
        EXPECT_EQ(f.rejectedStencil, gp.rejectedStencil) << c.name;
        EXPECT_EQ(f.rejectedDepthBounds, gp.rejectedDepthBounds) << c.name;
        EXPECT_EQ(f.zcullRejected, gp.zcullRejected) << c.name;
        EXPECT_EQ(f.fragmentsShaded, gp.fragmentsShaded) << c.name;
        EXPECT_EQ(f.ropWrites, gp.ropWrites) << c.name;
        EXPECT_GT(f.samplesPassed, 0u) << c.name;
    }
}

// The fill rule on the SIMD path: additive blending of 1/255 counts the fragments reaching each
// sample, which must be exactly one, at every sample count, raster thread count and on surfaces
// with odd sizes.
TEST(FastPath, MeshTilingTheScreenAddsToEverySampleExactlyOnce) {
    for (uint32_t samples : {1u, 2u, 4u}) {
        for (uint32_t threads : {1u, 3u}) {
            Raster r(threads);
            r.surface(97, 61, samples);  // the jittered grids of FillRule.MeshTilingTheScreen…
            r.clear(0, 1.0f, 0);
            r.program(kFpConstant, {1.0f / 255, 1.0f / 255, 1.0f / 255, 1.0f / 255});
            namespace bf = gcm::BlendFactor;
            ASSERT_TRUE(r.w.put(a::NV4097_SET_BLEND_ENABLE{.enable = true}) &&
                        r.w.put(a::NV4097_SET_BLEND_FUNC_SFACTOR{.rgb = bf::ONE, .alpha = bf::ONE}) &&
                        r.w.put(a::NV4097_SET_BLEND_FUNC_DFACTOR{.rgb = bf::ONE, .alpha = bf::ONE}));
            std::vector<std::array<float, 8>> v;
            std::vector<uint32_t> idx;
            grid(13, samples, v, idx);
            r.draw(v, gcm::Primitive::TRIANGLES, idx);
            r.run();
            uint32_t wrong = 0;
            for (uint32_t y = 0; y < r.t.height; ++y)
                for (uint32_t x = 0; x < r.t.width; ++x)
                    for (uint32_t s = 0; s < samples; ++s)
                        if (r.color(x, y, s) != 0x01010101u) ++wrong;
            EXPECT_EQ(wrong, 0u) << samples << "x, " << threads << " threads: samples not covered exactly once";
            EXPECT_EQ(r.rsx.counters().ropWrites, uint64_t{r.t.width} * r.t.height * samples);
        }
    }
}

// ---- ZCULL --------------------------------------------------------------------------------------

namespace {

// A random scene of many draws over one surface, each with random depth, stencil (one- or
// two-sided, every op), depth bounds, program and blend state, with scissored partial clears and
// INVALIDATE_ZCULL between them: the draws read and write depth and stencil that earlier draws
// left, so the ZCULL memory is kept across draws with every kind of update.
void randomZetaScene(Raster& r, uint32_t samples, uint32_t seed) {
    std::mt19937 rng(seed);
    auto pick = [&](uint32_t n) { return static_cast<uint32_t>(rng() % n); };
    std::uniform_real_distribution<float> u(-1.2f, 1.2f), z01(0.0f, 1.0f), col(0.0f, 1.0f), small(-0.3f, 0.3f);
    r.surface(77, 45, samples);  // odd: blocks the surface only partly covers
    r.clear(0x10203040, 0.7f, 2);
    namespace cfn = gcm::CompareFunc;
    namespace so = gcm::StencilOp;
    const uint32_t funcs[8] = {cfn::NEVER, cfn::LESS, cfn::EQUAL, cfn::LEQUAL, cfn::GREATER, cfn::NOTEQUAL, cfn::GEQUAL, cfn::ALWAYS};
    const uint32_t ops[8] = {so::KEEP, so::ZERO, so::REPLACE, so::INCR, so::DECR, so::INVERT, so::INCR_WRAP, so::DECR_WRAP};
    const uint32_t masks[4] = {0xFF, 0x01, 0x03, 0x00};
    for (int d = 0; d < 30; ++d) {
        const uint32_t kind = pick(10);
        if (kind == 0) {  // a partial clear under a scissor
            const uint32_t x = pick(60), y = pick(30);
            ASSERT_TRUE(r.w.put(a::NV4097_SET_SCISSOR_HORIZONTAL{.x = x, .width = 1 + pick(40)}) &&
                        r.w.put(a::NV4097_SET_SCISSOR_VERTICAL{.y = y, .height = 1 + pick(30)}));
            r.clear(0x01020304, z01(rng), pick(4), pick(2) ? 0xF3u : (pick(2) ? 0x01u : 0x02u));
            ASSERT_TRUE(r.w.put(a::NV4097_SET_SCISSOR_HORIZONTAL{.x = 0, .width = 77}) &&
                        r.w.put(a::NV4097_SET_SCISSOR_VERTICAL{.y = 0, .height = 45}));
            continue;
        }
        if (kind == 1) {
            ASSERT_TRUE(r.w.put(a::NV4097_INVALIDATE_ZCULL{}));
        }
        // Depth.
        const bool depthTest = pick(5) != 0;
        ASSERT_TRUE(r.w.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = depthTest}) &&
                    r.w.put(a::NV4097_SET_DEPTH_FUNC{.func = pick(3) ? funcs[1 + pick(6) % 6] : funcs[pick(8)]}) &&
                    r.w.put(a::NV4097_SET_DEPTH_MASK{.enable = pick(2) != 0}));
        // Stencil: the light passes' EQUAL / ALWAYS with KEEP, ZERO and REPLACE most of the time.
        const bool stencil = pick(2) != 0;
        auto func = [&] { return pick(2) ? (pick(2) ? cfn::EQUAL : cfn::ALWAYS) : funcs[pick(8)]; };
        auto op = [&] { return pick(2) ? ops[pick(3)] : ops[pick(8)]; };
        ASSERT_TRUE(r.w.put(a::NV4097_SET_STENCIL_TEST_ENABLE{.enable = stencil}) && r.w.put(a::NV4097_SET_STENCIL_FUNC{.func = func()}) &&
                    r.w.put(a::NV4097_SET_STENCIL_FUNC_REF{.ref = pick(4)}) && r.w.put(a::NV4097_SET_STENCIL_FUNC_MASK{.mask = masks[pick(3)]}) &&
                    r.w.put(a::NV4097_SET_STENCIL_MASK{.mask = masks[pick(4)]}) && r.w.put(a::NV4097_SET_STENCIL_OP_FAIL{.op = op()}) &&
                    r.w.put(a::NV4097_SET_STENCIL_OP_ZFAIL{.op = op()}) && r.w.put(a::NV4097_SET_STENCIL_OP_ZPASS{.op = op()}) &&
                    r.w.put(a::NV4097_SET_TWO_SIDED_STENCIL_TEST_ENABLE{.enable = pick(3) == 0}) &&
                    r.w.put(a::NV4097_SET_BACK_STENCIL_FUNC{.func = func()}) && r.w.put(a::NV4097_SET_BACK_STENCIL_FUNC_REF{.ref = pick(4)}) &&
                    r.w.put(a::NV4097_SET_BACK_STENCIL_FUNC_MASK{.mask = masks[pick(3)]}) &&
                    r.w.put(a::NV4097_SET_BACK_STENCIL_MASK{.mask = masks[pick(4)]}) && r.w.put(a::NV4097_SET_BACK_STENCIL_OP_FAIL{.op = op()}) &&
                    r.w.put(a::NV4097_SET_BACK_STENCIL_OP_ZFAIL{.op = op()}) && r.w.put(a::NV4097_SET_BACK_STENCIL_OP_ZPASS{.op = op()}));
        // Depth bounds.
        const float b0 = z01(rng), b1 = z01(rng);
        ASSERT_TRUE(r.w.put(a::NV4097_SET_DEPTH_BOUNDS_TEST_ENABLE{.enable = pick(5) < 2}) &&
                    r.w.put(a::NV4097_SET_DEPTH_BOUNDS_MIN{.value = std::min(b0, b1)}) &&
                    r.w.put(a::NV4097_SET_DEPTH_BOUNDS_MAX{.value = std::max(b0, b1)}));
        // Program, blend, culling.
        const uint32_t programs[3] = {0, kFpVarying, kFpKill};
        r.program(programs[pick(3)], {0.25f, 0.5f, 0.75f, 1.0f});
        namespace bf = gcm::BlendFactor;
        ASSERT_TRUE(r.w.put(a::NV4097_SET_BLEND_ENABLE{.enable = pick(3) == 0}) &&
                    r.w.put(a::NV4097_SET_BLEND_FUNC_SFACTOR{.rgb = bf::ONE, .alpha = bf::ONE}) &&
                    r.w.put(a::NV4097_SET_BLEND_FUNC_DFACTOR{.rgb = bf::ONE, .alpha = bf::ONE}) &&
                    r.w.put(a::NV4097_SET_ZCULL_EN{.value = pick(8) ? 1u : 0u}));
        // Triangles: large ones (whole blocks) and small ones, flat or sloped in depth.
        std::vector<std::array<float, 8>> v;
        const int count = 1 + static_cast<int>(pick(12));
        for (int i = 0; i < count; ++i) {
            const float cx = u(rng), cy = u(rng), cz = z01(rng) * 2 - 1, slope = pick(2) ? 0.0f : 0.4f;
            const bool large = pick(2) != 0;
            for (int k = 0; k < 3; ++k) {
                const float dx = large ? u(rng) * 1.5f : small(rng), dy = large ? u(rng) * 1.5f : small(rng);
                v.push_back(V(cx + dx, cy + dy, std::clamp(cz + slope * dx, -1.0f, 1.0f), 1, col(rng), col(rng), col(rng), col(rng)));
            }
        }
        r.draw(v);
    }
    r.run();
}

}  // namespace

// ZCULL is conservative: with it on or off, on either tile path, every byte of colour, depth and
// stencil is the same, and the samples it rejects are exactly those the per-sample tests reject
// without it.
TEST(Zcull, ImagesAreTheSameBitsWithAndWithout) {
    uint64_t rejectedOverall = 0;
    for (uint32_t samples : {1u, 2u, 4u}) {
        for (uint32_t seed = 1; seed <= 6; ++seed) {
            std::vector<uint8_t> reference;
            RsxCounters off{};
            for (int variant = 0; variant < 4; ++variant) {
                const bool zcull = variant & 1;
                const RasterPath path = variant & 2 ? RasterPath::kGeneralOnly : RasterPath::kAuto;
                Raster r(2, nullptr, path, zcull);
                randomZetaScene(r, samples, seed * 7 + samples);
                const std::vector<uint8_t> bytes = r.surfaceBytes();
                const RsxCounters k = r.rsx.counters();
                if (variant == 0) {
                    reference = bytes;
                    off = k;
                    EXPECT_EQ(k.zcullRejected, 0u);
                    continue;
                }
                EXPECT_TRUE(bytes == reference) << samples << "x seed " << seed << " variant " << variant;
                EXPECT_EQ(k.samplesPassed, off.samplesPassed) << samples << "x seed " << seed << " variant " << variant;
                EXPECT_EQ(k.ropWrites, off.ropWrites) << samples << "x seed " << seed << " variant " << variant;
                EXPECT_EQ(k.samplesTested + k.zcullRejected, off.samplesTested) << samples << "x seed " << seed << " variant " << variant;
                EXPECT_LE(k.rejectedDepthBounds + k.rejectedStencil + k.rejectedDepth, off.rejectedDepthBounds + off.rejectedStencil + off.rejectedDepth);
                if (zcull) rejectedOverall += k.zcullRejected;
            }
        }
    }
    EXPECT_GT(rejectedOverall, 0u) << "the scenes must exercise ZCULL's rejection";
}

// What ZCULL rejects and when, on a surface of whole blocks: depth bounds against the stored
// depth, a stencil value that fails, a depth that fails; a draw that writes depth updates the
// blocks it wrote; INVALIDATE_ZCULL and SET_ZCULL_EN 0 stop the rejection (per-sample tests
// still reject); ZCULL_STATS reports what was rejected while the statistics were enabled.
TEST(Zcull, RejectsBlocksAndReportsIt) {
    struct PerDraw : RsxObserver {
        std::vector<DrawCounters> draws;
        void onDraw(const DrawCounters& d) override { draws.push_back(d); }
    } log;
    for (uint32_t samples : {1u, 2u}) {
        log.draws.clear();
        Raster r(2, &log);
        r.surface(64, 32, samples);
        r.clear(0, 0.9f, 0);
        r.program(kFpConstant, {1, 0, 0, 1});
        const uint64_t all = 64u * 32u * samples;
        // Window depth = z / 2 + 0.5.
        auto fullScreen = [&](float windowDepth) {
            const float z = windowDepth * 2 - 1;
            r.draw({V(-1, -1, z), V(3, -1, z), V(-1, 3, z)});
        };
        ASSERT_TRUE(r.w.put(a::NV4097_SET_ZCULL_STATS_ENABLE{.enable = true}) &&
                    r.w.put(a::NV4097_CLEAR_REPORT_VALUE{.type = gcm::ReportType::ZCULL_STATS}));
        // 0: bounds [0.1, 0.5] miss the stored 0.9.
        ASSERT_TRUE(r.w.put(a::NV4097_SET_DEPTH_BOUNDS_TEST_ENABLE{.enable = true}) &&
                    r.w.put(a::NV4097_SET_DEPTH_BOUNDS_MIN{.value = 0.1f}) && r.w.put(a::NV4097_SET_DEPTH_BOUNDS_MAX{.value = 0.5f}));
        fullScreen(0.3f);
        ASSERT_TRUE(r.w.put(a::NV4097_SET_DEPTH_BOUNDS_TEST_ENABLE{.enable = false}));
        // 1: stencil EQUAL 1 against the cleared 0 (fail op KEEP).
        ASSERT_TRUE(r.w.put(a::NV4097_SET_STENCIL_TEST_ENABLE{.enable = true}) &&
                    r.w.put(a::NV4097_SET_STENCIL_FUNC{.func = gcm::CompareFunc::EQUAL}) && r.w.put(a::NV4097_SET_STENCIL_FUNC_REF{.ref = 1}) &&
                    r.w.put(a::NV4097_SET_STENCIL_OP_ZPASS{.op = gcm::StencilOp::ZERO}));
        fullScreen(0.3f);
        // 2: the same with a fail op that writes: ZCULL must not reject (the per-sample test does).
        ASSERT_TRUE(r.w.put(a::NV4097_SET_STENCIL_OP_FAIL{.op = gcm::StencilOp::INCR}));
        fullScreen(0.3f);
        ASSERT_TRUE(r.w.put(a::NV4097_SET_STENCIL_TEST_ENABLE{.enable = false}) &&
                    r.w.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = true}) &&
                    r.w.put(a::NV4097_SET_DEPTH_FUNC{.func = gcm::CompareFunc::LESS}));
        // 3: depth 0.95 fails LESS against 0.9 everywhere.
        fullScreen(0.95f);
        // 4: depth 0.5 passes and writes; 5: then 0.7 fails against the blocks' new z max 0.5.
        fullScreen(0.5f);
        fullScreen(0.7f);
        // 6: after INVALIDATE_ZCULL the blocks are unknown: the per-sample test rejects, and the
        // blocks the draw could have written are described again from memory, so 7 is rejected.
        ASSERT_TRUE(r.w.put(a::NV4097_INVALIDATE_ZCULL{}));
        fullScreen(0.7f);
        // 8 writes 0.4; 9 fails against it with SET_ZCULL_EN 0: no ZCULL rejection; 10 with it on.
        fullScreen(0.7f);
        fullScreen(0.4f);
        ASSERT_TRUE(r.w.put(a::NV4097_SET_ZCULL_EN{.value = 0}));
        fullScreen(0.6f);
        ASSERT_TRUE(r.w.put(a::NV4097_SET_ZCULL_EN{.value = 1}) && r.w.put(a::NV4097_SET_ZCULL_STATS_ENABLE{.enable = false}));
        fullScreen(0.6f);  // not counted in the statistics
        ASSERT_TRUE(r.w.put(a::NV4097_GET_REPORT{.offset = 0x20, .type = gcm::ReportType::ZCULL_STATS}) &&
                    r.w.put(a::NV4097_GET_REPORT{.offset = 0x30, .type = gcm::ReportType::ZCULL_STATS3}));
        r.run();
        ASSERT_EQ(log.draws.size(), 11u);
        const bool rejectedExpected[11] = {true, true, false, true, false, true, false, true, false, false, true};
        uint64_t statsRejected = 0, statsTested = 0;
        for (size_t i = 0; i < 11; ++i) {
            const DrawCounters& d = log.draws[i];
            EXPECT_EQ(d.zcullRejected, rejectedExpected[i] ? all : 0u) << samples << "x draw " << i;
            EXPECT_EQ(d.samplesTested + d.zcullRejected, all) << samples << "x draw " << i;
            if (i < 10) statsRejected += d.zcullRejected, statsTested += d.samplesTested;
        }
        EXPECT_EQ(log.draws[0].rejectedDepthBounds, 0u);
        EXPECT_EQ(log.draws[2].rejectedStencil, all);
        EXPECT_EQ(log.draws[6].rejectedDepth, all);
        EXPECT_EQ(log.draws[9].rejectedDepth, all);
        EXPECT_EQ(r.zs(5, 5) >> 8, static_cast<uint32_t>(std::lround(0.4 * 0xFFFFFF)));
        EXPECT_EQ(r.stencil(5, 5), 1u);  // draw 2's INCR on fail
        EXPECT_EQ(r.rsx.memory().readReport(0x20).value, statsRejected);
        EXPECT_EQ(r.rsx.memory().readReport(0x30).value, statsTested);
        EXPECT_GT(r.rsx.counters().zcullPairsRejected, 0u);
    }
}

// Writes ZCULL cannot see from a draw's depth stage make its blocks stale: a blit into the zeta
// buffer forgets them; a host write needs INVALIDATE_ZCULL (as on the hardware).
TEST(Zcull, BlitIntoTheZetaBufferAndInvalidate) {
    for (int how = 0; how < 2; ++how) {
        Raster r;
        r.surface(32, 32);
        r.clear(0, 0.0f, 0);  // nearest depth: a LESS draw is ZCULL-rejected everywhere
        r.program(kFpConstant, {0, 1, 0, 1});
        ASSERT_TRUE(r.w.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = true}) &&
                    r.w.put(a::NV4097_SET_DEPTH_FUNC{.func = gcm::CompareFunc::LESS}));
        r.draw({V(-1, -1, 0), V(3, -1, 0), V(-1, 3, 0)});
        r.run();
        ASSERT_EQ(r.color(3, 3), 0u);
        // Far depth (0xFFFFFF, stencil 0) into the zeta buffer: by a blit, or by the host.
        constexpr uint32_t kSource = 0xE00000;
        const std::vector<uint32_t> far(32 * 32, 0xFFFFFF00u);
        if (how == 0) {
            ASSERT_TRUE(r.rsx.memory().writeLocal(kSource, std::as_bytes(std::span(far))));
            auto set = [&](Method m, uint32_t v) { return r.w.putRaw(m, 0, v); };
            ASSERT_TRUE(set(Method::NV3089_SET_CONTEXT_DMA_IMAGE, gcm::ContextDma::MEMORY_FRAME_BUFFER) &&
                        set(Method::NV3089_SET_CONTEXT_SURFACE, gcm::ContextSurface::SURFACE2D) &&
                        set(Method::NV3089_SET_COLOR_FORMAT, gcm::TransferScaleFormat::A8R8G8B8) &&
                        set(Method::NV3089_SET_OPERATION, gcm::TransferOperation::SRCCOPY) &&
                        set(Method::NV3089_CLIP_POINT, a::NV3089_CLIP_POINT{.x = 0, .y = 0}.pack()) &&
                        set(Method::NV3089_CLIP_SIZE, a::NV3089_CLIP_SIZE{.width = 32, .height = 32}.pack()) &&
                        set(Method::NV3089_IMAGE_OUT_POINT, a::NV3089_IMAGE_OUT_POINT{.x = 0, .y = 0}.pack()) &&
                        set(Method::NV3089_IMAGE_OUT_SIZE, a::NV3089_IMAGE_OUT_SIZE{.width = 32, .height = 32}.pack()) &&
                        set(Method::NV3089_DS_DX, 1u << 20) && set(Method::NV3089_DT_DY, 1u << 20) &&
                        set(Method::NV3089_IMAGE_IN_SIZE, a::NV3089_IMAGE_IN_SIZE{.width = 32, .height = 32}.pack()) &&
                        set(Method::NV3089_IMAGE_IN_FORMAT, a::NV3089_IMAGE_IN_FORMAT{.pitch = 32 * 4, .origin = gcm::TransferOrigin::CORNER,
                                                                                     .interpolator = gcm::TransferInterpolator::ZOH}.pack()) &&
                        set(Method::NV3089_IMAGE_IN_OFFSET, kSource) &&
                        set(Method::NV3062_SET_CONTEXT_DMA_IMAGE_DESTIN, gcm::ContextDma::MEMORY_FRAME_BUFFER) &&
                        set(Method::NV3062_SET_COLOR_FORMAT, gcm::Surface2dFormat::A8R8G8B8) &&
                        set(Method::NV3062_SET_PITCH, a::NV3062_SET_PITCH{.source = 32 * 4, .destin = r.t.zpitch()}.pack()) &&
                        set(Method::NV3062_SET_OFFSET_DESTIN, kZetaOffset) &&
                        set(Method::NV3089_IMAGE_IN, a::NV3089_IMAGE_IN{.x = 0, .y = 0}.pack()));
        } else {
            ASSERT_TRUE(r.rsx.memory().writeLocal(kZetaOffset, std::as_bytes(std::span(far))));
            ASSERT_TRUE(r.w.put(a::NV4097_INVALIDATE_ZCULL{}));
        }
        r.draw({V(-1, -1, 0), V(3, -1, 0), V(-1, 3, 0)});
        r.run();
        EXPECT_EQ(r.zs(3, 3) >> 8, static_cast<uint32_t>(std::lround(0.5 * 0xFFFFFF)));
        EXPECT_EQ(r.color(3, 3), 0xFF00FF00u) << (how == 0 ? "blit" : "host write + INVALIDATE_ZCULL");
    }
}

// The tile rasterizer's builds (SSE2, AVX2) write the same bits and count the same, on scenes
// that reach every specialisation of its chain: the random depth/stencil/bounds scenes at every
// sample count, on both raster paths.
TEST(Isa, EveryBuildWritesTheSameBits) {
    if (!__builtin_cpu_supports("avx2")) GTEST_SKIP() << "this CPU has no AVX2: only the SSE2 build can run";
    for (uint32_t samples : {1u, 2u, 4u}) {
        for (RasterPath path : {RasterPath::kAuto, RasterPath::kGeneralOnly}) {
            std::vector<uint8_t> bytes[2];
            RsxCounters k[2];
            for (int i = 0; i < 2; ++i) {
                const RasterIsa isa = i == 0 ? RasterIsa::kSse2 : RasterIsa::kAvx2;
                Raster r(2, nullptr, path, true, isa);
                ASSERT_EQ(r.rsx.rasterIsa(), isa);
                randomZetaScene(r, samples, 40 + samples);
                bytes[i] = r.surfaceBytes();
                k[i] = r.rsx.counters();
            }
            EXPECT_TRUE(bytes[0] == bytes[1]) << samples << "x: the AVX2 build wrote different bits";
            EXPECT_EQ(k[0].samplesTested, k[1].samplesTested) << samples << "x";
            EXPECT_EQ(k[0].samplesPassed, k[1].samplesPassed) << samples << "x";
            EXPECT_EQ(k[0].zcullRejected, k[1].zcullRejected) << samples << "x";
            EXPECT_EQ(k[0].ropWrites, k[1].ropWrites) << samples << "x";
            EXPECT_GT(k[0].samplesPassed, 0u) << samples << "x";
        }
    }
}

TEST(Isa, AutoPicksAvx2WhenTheCpuHasIt) {
    Raster r;
    EXPECT_EQ(r.rsx.rasterIsa(), __builtin_cpu_supports("avx2") ? RasterIsa::kAvx2 : RasterIsa::kSse2);
}

// The light passes' pattern — geometry, then volumes with depth bounds, a stencil mark (null
// program) and an additive stencil-tested shade, 2× MSAA, ZCULL on — gives the same bits with one
// raster thread and with two, run after run.
TEST(Threads, LightVolumesGiveIdenticalBitsForAnyThreadCount) {
    std::vector<uint8_t> ref;
    for (int run = 0; run < 6; ++run) {
        Raster r(run == 0 ? 1 : 2);
        r.surface(640, 400, 2);
        r.clear(0, 1.0f, 0);
        std::mt19937 rng(5);
        std::uniform_real_distribution<float> u(-1.0f, 1.0f), z(-0.9f, 0.9f), c(0.0f, 0.3f);
        r.program(kFpVarying);
        ASSERT_TRUE(r.w.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = true}));
        std::vector<std::array<float, 8>> geo;
        for (int i = 0; i < 400; ++i) {
            const float cx = u(rng), cy = u(rng), cz = z(rng);
            for (int k = 0; k < 3; ++k) geo.push_back(V(cx + u(rng) * 0.4f, cy + u(rng) * 0.4f, cz, 1, c(rng), c(rng), c(rng), 1));
        }
        r.draw(geo);
        namespace so = gcm::StencilOp;
        namespace bf = gcm::BlendFactor;
        for (int l = 0; l < 60; ++l) {
            const float cx = u(rng), cy = u(rng), cz = z(rng), rad = 0.1f + 0.3f * c(rng);
            std::vector<std::array<float, 8>> vol;
            for (int k = 0; k < 8; ++k) {
                const float a0 = k * 0.785f, a1 = (k + 1) * 0.785f;
                vol.push_back(V(cx, cy, cz, 1, c(rng), c(rng), c(rng), 1));
                vol.push_back(V(cx + rad * std::cos(a0), cy + rad * std::sin(a0), cz, 1, c(rng), c(rng), c(rng), 1));
                vol.push_back(V(cx + rad * std::cos(a1), cy + rad * std::sin(a1), cz, 1, c(rng), c(rng), c(rng), 1));
            }
            const float db0 = std::max(0.0f, cz * 0.5f + 0.5f - 0.2f), db1 = std::min(1.0f, cz * 0.5f + 0.5f + 0.2f);
            ASSERT_TRUE(r.w.put(a::NV4097_SET_DEPTH_BOUNDS_TEST_ENABLE{.enable = true}) &&
                        r.w.put(a::NV4097_SET_DEPTH_BOUNDS_MIN{.value = db0}) && r.w.put(a::NV4097_SET_DEPTH_BOUNDS_MAX{.value = db1}) &&
                        r.w.put(a::NV4097_SET_DEPTH_MASK{.enable = false}) && r.w.put(a::NV4097_SET_STENCIL_TEST_ENABLE{.enable = true}) &&
                        r.w.put(a::NV4097_SET_DEPTH_FUNC{.func = gcm::CompareFunc::GEQUAL}) &&
                        r.w.put(a::NV4097_SET_STENCIL_FUNC{.func = gcm::CompareFunc::ALWAYS}) && r.w.put(a::NV4097_SET_STENCIL_FUNC_REF{.ref = 1}) &&
                        r.w.put(a::NV4097_SET_STENCIL_OP_ZPASS{.op = so::REPLACE}) && r.w.put(a::NV4097_SET_STENCIL_OP_ZFAIL{.op = so::ZERO}) &&
                        r.w.put(a::NV4097_SET_BLEND_ENABLE{.enable = false}) && r.w.putRaw(Method::NV4097_SET_COLOR_MASK, 0, 0));
            r.program(0);
            r.draw(vol);
            ASSERT_TRUE(r.w.put(a::NV4097_SET_DEPTH_FUNC{.func = gcm::CompareFunc::LEQUAL}) &&
                        r.w.put(a::NV4097_SET_STENCIL_FUNC{.func = gcm::CompareFunc::EQUAL}) &&
                        r.w.put(a::NV4097_SET_STENCIL_OP_ZPASS{.op = so::ZERO}) && r.w.put(a::NV4097_SET_STENCIL_OP_ZFAIL{.op = so::ZERO}) &&
                        r.w.put(a::NV4097_SET_BLEND_ENABLE{.enable = true}) &&
                        r.w.put(a::NV4097_SET_BLEND_FUNC_SFACTOR{.rgb = bf::ONE, .alpha = bf::ONE}) &&
                        r.w.put(a::NV4097_SET_BLEND_FUNC_DFACTOR{.rgb = bf::ONE, .alpha = bf::ONE}) &&
                        r.w.putRaw(Method::NV4097_SET_COLOR_MASK, 0, 0x01010101));
            r.program(kFpVarying);
            r.draw(vol);
            if (l % 10 == 9) r.run();
        }
        r.run();
        const auto b = r.surfaceBytes();
        if (run == 0) {
            EXPECT_GT(r.rsx.counters().samplesPassed, 0u);
            EXPECT_GT(r.rsx.counters().zcullRejected, 0u);
        }
        if (run == 0) ref = b;
        else EXPECT_TRUE(b == ref) << "run " << run;
    }
}
