#include "rasterizer.h"

#include <pthread.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>

#include "cmdbuf/method.h"
#include "common/check.h"
#include "half.h"
#include "fragment_ops.h"
#include "raster_internal.h"
#include "texture.h"
#include "zcull.h"

namespace cf::gpu {

namespace g = cmdbuf::gcm;

void DrawStats::add(const DrawStats& o) {
    vertices += o.vertices;
    trianglesSetUp += o.trianglesSetUp;
    trianglesCulled += o.trianglesCulled;
    trianglesClipped += o.trianglesClipped;
    samplesTested += o.samplesTested;
    rejectedDepthBounds += o.rejectedDepthBounds;
    rejectedStencil += o.rejectedStencil;
    rejectedDepth += o.rejectedDepth;
    rejectedKill += o.rejectedKill;
    samplesPassed += o.samplesPassed;
    fragmentsShaded += o.fragmentsShaded;
    textureTaps += o.textureTaps;
    ropWrites += o.ropWrites;
    depthWrites += o.depthWrites;
    clearedBytes += o.clearedBytes;
    zcullRejected += o.zcullRejected;
    zcullPairsTested += o.zcullPairsTested;
    zcullPairsRejected += o.zcullPairsRejected;
}

// ---- TilePool ---------------------------------------------------------------------------------

TilePool::TilePool(uint32_t threads, const std::string& name) {
    const uint32_t n = std::max<uint32_t>(threads, 1);
    for (uint32_t w = 1; w < n; ++w) {
        m_workers.emplace_back([this, w, name] {
            pthread_setname_np(pthread_self(), (name + " tile" + std::to_string(w)).substr(0, 15).c_str());
            workerLoop(w);
        });
    }
}

TilePool::~TilePool() {
    {
        std::lock_guard lk(m_mutex);
        m_stop = true;
    }
    m_start.notify_all();
    for (auto& t : m_workers) t.join();
}

void TilePool::run(uint32_t tasks, const std::function<void(uint32_t, uint32_t)>& fn) {
    if (tasks == 0) return;
    if (m_workers.empty() || tasks == 1) {
        for (uint32_t t = 0; t < tasks; ++t) fn(t, 0);
        return;
    }
    {
        std::lock_guard lk(m_mutex);
        m_fn = &fn;
        m_tasks = tasks;
        m_next.store(0);
        m_running = static_cast<uint32_t>(m_workers.size());
        ++m_generation;
    }
    m_start.notify_all();
    for (uint32_t t; (t = m_next.fetch_add(1)) < tasks;) fn(t, 0);
    std::unique_lock lk(m_mutex);
    m_done.wait(lk, [&] { return m_running == 0; });
    m_fn = nullptr;
}

void TilePool::workerLoop(uint32_t worker) {
    uint64_t seen = 0;
    while (true) {
        const std::function<void(uint32_t, uint32_t)>* fn;
        uint32_t tasks;
        {
            std::unique_lock lk(m_mutex);
            m_start.wait(lk, [&] { return m_stop || m_generation != seen; });
            if (m_stop) return;
            seen = m_generation;
            fn = m_fn;
            tasks = m_tasks;
        }
        for (uint32_t t; (t = m_next.fetch_add(1)) < tasks;) (*fn)(t, worker);
        std::lock_guard lk(m_mutex);
        if (--m_running == 0) m_done.notify_all();
    }
}

// ---- the fragment program's texture access ----------------------------------------------------

class QuadTextures {
public:
    std::array<TextureSampler, 16> units;
};

void quadSample(FragmentQuad& q, uint32_t unit, const float u[4], const float v[4], float out[4][4]) {
    DCHECK(q.textures && unit < 16);
    TextureSampler& s = q.textures->units[unit & 15];
    if (!s.bound()) {
        for (int i = 0; i < 4; ++i) out[i][0] = out[i][1] = out[i][2] = 0, out[i][3] = 1;
        return;
    }
    s.sampleQuad(u, v, out);
}

void quadCompare(FragmentQuad& q, uint32_t unit, const float u[4], const float v[4], const float ref[4], float out[4]) {
    DCHECK(q.textures && unit < 16);
    TextureSampler& s = q.textures->units[unit & 15];
    if (!s.bound()) {
        for (int i = 0; i < 4; ++i) out[i] = 1;
        return;
    }
    s.sampleQuadCompare(u, v, ref, out);
}

namespace {

using namespace raster;

constexpr float kGuardBand = 8192.0f;  // pixels beyond the viewport before clipping against it

void blendFactor(uint32_t f, const float src[4], const float dst[4], const float constant[4], float out[4]) {
    for (int c = 0; c < 4; ++c) {
        const bool alpha = c == 3;
        float v;
        switch (f) {
            case g::BlendFactor::ZERO: v = 0; break;
            case g::BlendFactor::ONE: v = 1; break;
            case g::BlendFactor::SRC_COLOR: v = src[c]; break;
            case g::BlendFactor::ONE_MINUS_SRC_COLOR: v = 1 - src[c]; break;
            case g::BlendFactor::SRC_ALPHA: v = src[3]; break;
            case g::BlendFactor::ONE_MINUS_SRC_ALPHA: v = 1 - src[3]; break;
            case g::BlendFactor::DST_ALPHA: v = dst[3]; break;
            case g::BlendFactor::ONE_MINUS_DST_ALPHA: v = 1 - dst[3]; break;
            case g::BlendFactor::DST_COLOR: v = dst[c]; break;
            case g::BlendFactor::ONE_MINUS_DST_COLOR: v = 1 - dst[c]; break;
            case g::BlendFactor::SRC_ALPHA_SATURATE: v = alpha ? 1 : std::min(src[3], 1 - dst[3]); break;
            case g::BlendFactor::CONSTANT_COLOR: v = constant[c]; break;
            case g::BlendFactor::ONE_MINUS_CONSTANT_COLOR: v = 1 - constant[c]; break;
            case g::BlendFactor::CONSTANT_ALPHA: v = constant[3]; break;
            case g::BlendFactor::ONE_MINUS_CONSTANT_ALPHA: v = 1 - constant[3]; break;
            default: v = 1; break;
        }
        out[c] = v;
    }
}

float blendEquation(uint32_t eq, float s, float sf, float d, float df) {
    switch (eq) {
        case g::BlendEquation::MIN: return std::min(s, d);
        case g::BlendEquation::MAX: return std::max(s, d);
        case g::BlendEquation::FUNC_SUBTRACT: return s * sf - d * df;
        case g::BlendEquation::FUNC_REVERSE_SUBTRACT: return d * df - s * sf;
        default: return s * sf + d * df;  // FUNC_ADD (and the signed variants, unmodelled)
    }
}

// ---- vertex fetch -----------------------------------------------------------------------------

struct BoundArray {
    const uint8_t* base = nullptr;  // address of vertex 0 (offset + base offset)
    uint32_t type = 0, size = 0, stride = 0, element = 0;
    Location location = Location::kLocal;
    uint64_t offset = 0;
};

uint32_t elementBytes(uint32_t type, uint32_t size) {
    switch (type) {
        case g::VertexType::F: return 4 * size;
        case g::VertexType::SF:
        case g::VertexType::S1:
        case g::VertexType::S32K: return 2 * size;
        case g::VertexType::UB:
        case g::VertexType::UB256: return size;
        case g::VertexType::CMP: return 4;
        default: return 0;
    }
}

void decodeAttribute(const BoundArray& a, const uint8_t* p, float out[4]) {
    out[0] = out[1] = out[2] = 0;
    out[3] = 1;
    switch (a.type) {
        case g::VertexType::F:
            for (uint32_t c = 0; c < a.size; ++c) std::memcpy(&out[c], p + 4 * c, 4);
            break;
        case g::VertexType::SF:
            for (uint32_t c = 0; c < a.size; ++c) {
                uint16_t h;
                std::memcpy(&h, p + 2 * c, 2);
                out[c] = halfToFloat(h);
            }
            break;
        case g::VertexType::S1:  // signed normalized short
            for (uint32_t c = 0; c < a.size; ++c) {
                int16_t v;
                std::memcpy(&v, p + 2 * c, 2);
                out[c] = std::max(static_cast<float>(v) / 32767.0f, -1.0f);
            }
            break;
        case g::VertexType::S32K:
            for (uint32_t c = 0; c < a.size; ++c) {
                int16_t v;
                std::memcpy(&v, p + 2 * c, 2);
                out[c] = static_cast<float>(v);
            }
            break;
        case g::VertexType::UB:
            for (uint32_t c = 0; c < a.size; ++c) out[c] = static_cast<float>(p[c]) / 255.0f;
            break;
        case g::VertexType::UB256:
            for (uint32_t c = 0; c < a.size; ++c) out[c] = static_cast<float>(p[c]);
            break;
        case g::VertexType::CMP: {  // 11:11:10 signed normalized
            uint32_t v;
            std::memcpy(&v, p, 4);
            auto sx = [](uint32_t bits, int n) {
                const int32_t s = static_cast<int32_t>(bits << (32 - n)) >> (32 - n);
                return std::max(static_cast<float>(s) / static_cast<float>((1 << (n - 1)) - 1), -1.0f);
            };
            out[0] = sx(v & 0x7FF, 11);
            out[1] = sx((v >> 11) & 0x7FF, 11);
            out[2] = sx(v >> 22, 10);
            break;
        }
        default: break;
    }
}

// ---- setup ------------------------------------------------------------------------------------

struct ClipVertex {
    float pos[4];
    float var[kMaxVaryings][4];
};

// Four planes through the same three window positions at once, one per lane: lane i of the
// result is the plane of the values v0[i], v1[i], v2[i]. Each lane runs the scalar formula's
// operations in its order (the division stays a division), so the planes are bit for bit the
// ones a plane-at-a-time setup would make.
using Float4 = float __attribute__((vector_size(16)));
struct Planes4 {
    Float4 a0, ax, ay;
};
inline Planes4 makePlanes4(const float x[3], const float y[3], Float4 v0, Float4 v1, Float4 v2) {
    const float det = (x[1] - x[0]) * (y[2] - y[0]) - (x[2] - x[0]) * (y[1] - y[0]);
    const float x10 = x[1] - x[0], x20 = x[2] - x[0], y10 = y[1] - y[0], y20 = y[2] - y[0];
    const Float4 d10 = v1 - v0, d20 = v2 - v0;
    const Float4 ax = (d10 * y20 - d20 * y10) / det;
    const Float4 ay = (d20 * x10 - d10 * x20) / det;
    return {v0 - ax * x[0] - ay * y[0], ax, ay};
}

// Clips a polygon against one plane (dist ≥ 0 is inside): Sutherland–Hodgman.
template <typename Dist>
uint32_t clipPolygon(const ClipVertex* in, uint32_t n, ClipVertex* out, uint32_t varyings, Dist dist) {
    uint32_t m = 0;
    for (uint32_t i = 0; i < n; ++i) {
        const ClipVertex& a = in[i];
        const ClipVertex& b = in[(i + 1) % n];
        const float da = dist(a), db = dist(b);
        if (da >= 0) out[m++] = a;
        if ((da >= 0) != (db >= 0)) {
            const float t = da / (da - db);
            ClipVertex& v = out[m++];
            for (int c = 0; c < 4; ++c) v.pos[c] = a.pos[c] + t * (b.pos[c] - a.pos[c]);
            for (uint32_t k = 0; k < varyings; ++k)
                for (int c = 0; c < 4; ++c) v.var[k][c] = a.var[k][c] + t * (b.var[k][c] - a.var[k][c]);
        }
    }
    return m;
}

struct SetupContext {
    const DrawState* s;
    uint32_t varyings;
    int32_t clipMinX, clipMinY, clipMaxX, clipMaxY;  // inclusive pixel bounds: surface clip ∩ scissor
    float gbx, gby;                                   // guard band in clip space (× w)
    std::vector<Triangle>* out;
    std::vector<VaryingPlanes>* planes;
    DrawStats* stats;
};

// What setup needs of a vertex after the perspective divide and the viewport: window x, y, z,
// 1/w, the window position in fixed point and the varyings divided by w. A function of the
// vertex alone, so an unclipped triangle reads it from the transformed vertex (computed once per
// vertex); a clipped polygon's vertices are projected when they are made.
struct WindowVertex {
    float wx, wy, wz, iw;
    int64_t X, Y;
    const float (*varW)[4];  // varyings / w
};

// Projects clip-space `pos` and writes `varyings` varyings / w to varW.
inline void project(const DrawState& s, const float* pos, const float (*var)[4], uint32_t varyings, WindowVertex& out,
                    float (*varW)[4]) {
    out.iw = 1.0f / pos[3];
    out.wx = pos[0] * out.iw * s.viewportScale[0] + s.viewportOffset[0];
    out.wy = pos[1] * out.iw * s.viewportScale[1] + s.viewportOffset[1];
    out.wz = pos[2] * out.iw * s.viewportScale[2] + s.viewportOffset[2];
    out.X = std::llrint(static_cast<double>(out.wx) * kOne);  // round to nearest (even): cvtsd2si
    out.Y = std::llrint(static_cast<double>(out.wy) * kOne);
    for (uint32_t k = 0; k < varyings; ++k)
        for (int c = 0; c < 4; ++c) varW[k][c] = var[k][c] * out.iw;
    out.varW = varW;
}

void setupTriangle(SetupContext& ctx, const WindowVertex* v) {
    const DrawState& s = *ctx.s;
    const float wx[3] = {v[0].wx, v[1].wx, v[2].wx}, wy[3] = {v[0].wy, v[1].wy, v[2].wy};
    const float wz[3] = {v[0].wz, v[1].wz, v[2].wz}, iw[3] = {v[0].iw, v[1].iw, v[2].iw};
    const int64_t X[3] = {v[0].X, v[1].X, v[2].X}, Y[3] = {v[0].Y, v[1].Y, v[2].Y};
    const int64_t area = (X[1] - X[0]) * (Y[2] - Y[0]) - (X[2] - X[0]) * (Y[1] - Y[0]);
    if (area == 0) {
        ++ctx.stats->trianglesCulled;
        return;
    }
    // Orientation is judged in NDC (x right, y up): window area times the viewport's flips.
    const float flip = (s.viewportScale[0] < 0) != (s.viewportScale[1] < 0) ? -1.0f : 1.0f;
    const bool ccw = (static_cast<float>(area) * flip) > 0;
    const bool front = (s.frontFace == g::FrontFace::CW) ? !ccw : ccw;
    if (s.cullEnable) {
        const bool cull = s.cullFace == g::CullFace::FRONT_AND_BACK || (s.cullFace == g::CullFace::FRONT && front) ||
                          (s.cullFace == g::CullFace::BACK && !front);
        if (cull) {
            ++ctx.stats->trianglesCulled;
            return;
        }
    }
    auto floorDiv = [](int64_t a) { return static_cast<int32_t>(a >= 0 ? a >> kSubPixelBits : -((-a + kOne - 1) >> kSubPixelBits)); };
    Triangle t;
    t.minX = std::max(ctx.clipMinX, floorDiv(std::min({X[0], X[1], X[2]})));
    t.minY = std::max(ctx.clipMinY, floorDiv(std::min({Y[0], Y[1], Y[2]})));
    t.maxX = std::min(ctx.clipMaxX, floorDiv(std::max({X[0], X[1], X[2]})));
    t.maxY = std::min(ctx.clipMaxY, floorDiv(std::max({Y[0], Y[1], Y[2]})));
    if (t.minX > t.maxX || t.minY > t.maxY) {
        ++ctx.stats->trianglesCulled;
        return;
    }
    int o[3] = {0, 1, 2};
    if (area < 0) std::swap(o[1], o[2]);  // positive orientation: inside is E ≥ 0
    t.front = front;
    for (int e = 0; e < 3; ++e) {
        const int i0 = o[e], i1 = o[(e + 1) % 3];
        const int64_t dx = X[i1] - X[i0], dy = Y[i1] - Y[i0];
        t.A[e] = -dy;
        t.B[e] = dx;
        t.C[e] = dy * X[i0] - dx * Y[i0];
        // Top-left rule (rows grow downward): a left edge goes up, a top edge goes right and is
        // horizontal. Samples exactly on other edges are outside.
        const bool topLeft = dy < 0 || (dy == 0 && dx > 0);
        if (!topLeft) t.C[e] -= 1;
    }
    // Depth and 1/w in lanes 0 and 1 of one plane computation, the varyings (attribute / w) four
    // components at a time.
    {
        const Planes4 p = makePlanes4(wx, wy, Float4{wz[0], iw[0], 0, 0}, Float4{wz[1], iw[1], 0, 0}, Float4{wz[2], iw[2], 0, 0});
        t.z = {p.a0[0], p.ax[0], p.ay[0]};
        t.invW = {p.a0[1], p.ax[1], p.ay[1]};
    }
    t.planes = static_cast<uint32_t>(ctx.planes->size());
    for (uint32_t k = 0; k < ctx.varyings; ++k) {
        Float4 a[3];
        for (int i = 0; i < 3; ++i) std::memcpy(&a[i], v[i].varW[k], sizeof a[i]);
        const Planes4 p = makePlanes4(wx, wy, a[0], a[1], a[2]);
        VaryingPlanes& vp = ctx.planes->emplace_back();
        std::memcpy(vp.a0, &p.a0, sizeof vp.a0);
        std::memcpy(vp.ax, &p.ax, sizeof vp.ax);
        std::memcpy(vp.ay, &p.ay, sizeof vp.ay);
    }
    ++ctx.stats->trianglesSetUp;
    ctx.out->push_back(t);
}

// Clip (near plane and guard band), project, set up.
// The transformed vertices of a draw, one record of `floats` floats each (TransformedVertex).
struct TransformedLayout {
    uint32_t count;  // varyings
    size_t floats;
    static TransformedLayout of(uint32_t varyings) { return {varyings, 12 + 8 * size_t{varyings}}; }
    // position (clip space) | wx wy wz 1/w | X, Y (int64) | varyings | varyings / w
    static const float* position(const float* v) { return v; }
    const float (*varyings(const float* v) const)[4] { return reinterpret_cast<const float(*)[4]>(v + 12); }
    float (*varyingsW(float* v) const)[4] { return reinterpret_cast<float(*)[4]>(v + 12 + 4 * count); }
    WindowVertex window(const float* v) const {
        WindowVertex w;
        w.wx = v[4], w.wy = v[5], w.wz = v[6], w.iw = v[7];
        std::memcpy(&w.X, v + 8, 8);
        std::memcpy(&w.Y, v + 10, 8);
        w.varW = reinterpret_cast<const float(*)[4]>(v + 12 + 4 * count);
        return w;
    }
    // Fills everything after the position and varyings the program wrote.
    void complete(const DrawState& s, float* v) const {
        WindowVertex w;
        project(s, v, varyings(v), count, w, varyingsW(v));
        v[4] = w.wx, v[5] = w.wy, v[6] = w.wz, v[7] = w.iw;
        std::memcpy(v + 8, &w.X, 8);
        std::memcpy(v + 10, &w.Y, 8);
    }
};

// v[i]: a transformed vertex (TransformedLayout).
void processTriangle(SetupContext& ctx, const TransformedLayout& layout, const float* const v[3]) {
    // Trivial reject: all three outside one frustum plane.
    auto outside = [&](auto f) { return f(v[0]) && f(v[1]) && f(v[2]); };
    if (outside([](const float* p) { return p[0] > p[3]; }) || outside([](const float* p) { return p[0] < -p[3]; }) ||
        outside([](const float* p) { return p[1] > p[3]; }) || outside([](const float* p) { return p[1] < -p[3]; }) ||
        outside([](const float* p) { return p[2] < -p[3]; }) || outside([](const float* p) { return p[2] > p[3]; })) {
        ++ctx.stats->trianglesCulled;
        return;
    }
    const float gx = ctx.gbx, gy = ctx.gby;
    bool needClip = false;
    for (int i = 0; i < 3; ++i) {
        const float* p = v[i];
        const float w = p[3];
        if (p[2] < -w || std::fabs(p[0]) > gx * w || std::fabs(p[1]) > gy * w || !(w > 0)) needClip = true;
    }
    if (!needClip) {
        const WindowVertex wv[3] = {layout.window(v[0]), layout.window(v[1]), layout.window(v[2])};
        setupTriangle(ctx, wv);
        return;
    }
    ClipVertex bufA[12], bufB[12];
    for (int i = 0; i < 3; ++i) {
        std::memcpy(bufA[i].pos, v[i], sizeof bufA[i].pos);
        std::memcpy(bufA[i].var, layout.varyings(v[i]), ctx.varyings * sizeof bufA[i].var[0]);
    }
    ++ctx.stats->trianglesClipped;
    uint32_t n = 3;
    const uint32_t vars = ctx.varyings;
    n = clipPolygon(bufA, n, bufB, vars, [](const ClipVertex& p) { return p.pos[2] + p.pos[3]; });  // near: z ≥ −w
    n = clipPolygon(bufB, n, bufA, vars, [](const ClipVertex& p) { return p.pos[3] - 1e-6f; });     // w > 0
    n = clipPolygon(bufA, n, bufB, vars, [](const ClipVertex& p) { return p.pos[3] - 1e-6f; });     // (keeps the ping-pong even)
    n = clipPolygon(bufB, n, bufA, vars, [gx](const ClipVertex& p) { return gx * p.pos[3] - p.pos[0]; });
    n = clipPolygon(bufA, n, bufB, vars, [gx](const ClipVertex& p) { return gx * p.pos[3] + p.pos[0]; });
    n = clipPolygon(bufB, n, bufA, vars, [gy](const ClipVertex& p) { return gy * p.pos[3] - p.pos[1]; });
    n = clipPolygon(bufA, n, bufB, vars, [gy](const ClipVertex& p) { return gy * p.pos[3] + p.pos[1]; });
    WindowVertex window[12];
    float varW[12][kMaxVaryings][4];
    for (uint32_t i = 0; i < n; ++i) project(*ctx.s, bufB[i].pos, bufB[i].var, vars, window[i], varW[i]);
    for (uint32_t i = 1; i + 1 < n; ++i) {
        const WindowVertex tri[3] = {window[0], window[i], window[i + 1]};
        setupTriangle(ctx, tri);
    }
}

// ---- raster -----------------------------------------------------------------------------------

inline uint32_t* zetaAt(const RasterContext& rc, uint32_t x, uint32_t y, uint32_t s) {
    const SamplePattern& p = *rc.pattern;
    const uint32_t sxCount = p.count >= 2 ? 2 : 1, syCount = p.count == 4 ? 2 : 1;
    return reinterpret_cast<uint32_t*>(rc.zeta + static_cast<size_t>(y * syCount + p.sy[s]) * rc.zetaPitch +
                                       static_cast<size_t>(x * sxCount + p.sx[s]) * 4);
}

inline uint8_t* colorAt(const RasterContext& rc, const Target& t, uint32_t x, uint32_t y, uint32_t s) {
    const SamplePattern& p = *rc.pattern;
    const uint32_t sxCount = p.count >= 2 ? 2 : 1, syCount = p.count == 4 ? 2 : 1;
    return t.base + static_cast<size_t>(y * syCount + p.sy[s]) * t.pitch +
           static_cast<size_t>(x * sxCount + p.sx[s]) * rc.colorBytes;
}

void readColor(uint32_t format, const uint8_t* p, float out[4]) {
    switch (format) {
        case g::SurfaceColorFormat::F_W16Z16Y16X16: {
            uint16_t h[4];
            std::memcpy(h, p, 8);
            for (int c = 0; c < 4; ++c) out[c] = halfToFloat(h[c]);
            return;
        }
        case g::SurfaceColorFormat::F_W32Z32Y32X32: std::memcpy(out, p, 16); return;
        case g::SurfaceColorFormat::F_X32:
            std::memcpy(out, p, 4);
            out[1] = out[2] = 0;
            out[3] = 1;
            return;
        default: {
            uint32_t v;
            std::memcpy(&v, p, 4);
            out[0] = unorm8(v >> 16);
            out[1] = unorm8(v >> 8);
            out[2] = unorm8(v);
            out[3] = unorm8(v >> 24);
            return;
        }
    }
}

void writeColor(uint32_t format, uint8_t* p, const float in[4], uint32_t mask) {
    switch (format) {
        case g::SurfaceColorFormat::F_W16Z16Y16X16: {
            uint16_t h[4];
            std::memcpy(h, p, 8);
            for (int c = 0; c < 4; ++c)
                if (mask & (1u << c)) h[c] = floatToHalf(in[c]);
            std::memcpy(p, h, 8);
            return;
        }
        case g::SurfaceColorFormat::F_W32Z32Y32X32: {
            float f[4];
            std::memcpy(f, p, 16);
            for (int c = 0; c < 4; ++c)
                if (mask & (1u << c)) f[c] = in[c];
            std::memcpy(p, f, 16);
            return;
        }
        case g::SurfaceColorFormat::F_X32:
            if (mask & 1u) std::memcpy(p, &in[0], 4);
            return;
        default: {
            if (mask == 0xF) {  // the common case: one packed store
                const uint32_t v = (toUnorm8(in[3]) << 24) | (toUnorm8(in[0]) << 16) | (toUnorm8(in[1]) << 8) | toUnorm8(in[2]);
                std::memcpy(p, &v, 4);
                return;
            }
            uint32_t v;
            std::memcpy(&v, p, 4);
            const uint32_t shift[4] = {16, 8, 0, 24};
            for (int c = 0; c < 4; ++c) {
                if (!(mask & (1u << c))) continue;
                v = (v & ~(0xFFu << shift[c])) | (toUnorm8(in[c]) << shift[c]);
            }
            std::memcpy(p, &v, 4);
            return;
        }
    }
}

void rasterTile(const RasterContext& rc, const BinRun* runs, size_t runCount, uint32_t tileX, uint32_t tileY,
                QuadTextures& textures, DrawStats& st) {
    const DrawState& s = *rc.s;
    const SamplePattern& pat = *rc.pattern;
    const uint32_t S = pat.count;
    const uint32_t sxCount = S >= 2 ? 2 : 1, syCount = S == 4 ? 2 : 1;
    const bool needZeta = s.depthTest || s.stencilTest || s.depthBounds;
    // Only depth, LESS-style, no stencil or bounds: the common G-buffer case gets a short path.
    const bool plainDepth = s.depthTest && !s.stencilTest && !s.depthBounds;
    const int32_t tx0 = static_cast<int32_t>(tileX * kTileSize), ty0 = static_cast<int32_t>(tileY * kTileSize);
    const int32_t tx1 = tx0 + static_cast<int32_t>(kTileSize) - 1, ty1 = ty0 + static_cast<int32_t>(kTileSize) - 1;

    // Sample slots of a quad: position relative to the quad's origin (1/256 px) and its place in
    // the super-sampled surfaces (row within the quad's sample rows, column in samples).
    const uint32_t slots = 4 * S;
    int64_t sdx[16], sdy[16];
    uint32_t srow[16], scol[16];
    for (uint32_t p = 0; p < 4; ++p) {
        for (uint32_t si = 0; si < S; ++si) {
            const uint32_t k = p * 4 + si;
            sdx[k] = int64_t{p & 1} * kOne + pat.x[si];
            sdy[k] = int64_t{p >> 1} * kOne + pat.y[si];
            srow[k] = (p >> 1) * syCount + pat.sy[si];
            scol[k] = (p & 1) * sxCount + pat.sx[si];
        }
    }
    (void)slots;
    const size_t zStride = rc.zetaPitch;

    FragmentQuad q;
    q.textures = &textures;
    q.constants = rc.fpConstants;
    q.constantCount = rc.fpConstantCount;
    uint64_t tested = 0, passedCount = 0, ropWrites = 0;
    const zcull::DrawPlan* zc = rc.zcull;
    const bool zcullReject = zc && zc->reject, zcullTrack = zc && zc->writesZeta;
    uint64_t dirty = 0;  // the tile's ZCULL blocks this draw may have written

    forEachTriangle(runs, runCount, [&](const Triangle& t, const VaryingPlanes* triPlanes) {
        const int32_t x0 = std::max(t.minX, tx0) & ~1, y0 = std::max(t.minY, ty0) & ~1;
        const int32_t x1 = std::min(t.maxX, tx1), y1 = std::min(t.maxY, ty1);
        if (x0 > x1 || y0 > y1) return;
        const uint64_t rejected = zcullReject ? zcull::rejectedBlocks(*zc, t, x0, y0, x1, y1, tileX, tileY, st) : 0;
        // Per triangle: each edge's value at every sample slot relative to the quad origin, and
        // the depth plane's offsets.
        int64_t o0[16], o1[16], o2[16];
        double dz[16];
        for (uint32_t p = 0; p < 4; ++p) {
            for (uint32_t si = 0; si < S; ++si) {
                const uint32_t k = p * 4 + si;
                o0[k] = t.A[0] * sdx[k] + t.B[0] * sdy[k];
                o1[k] = t.A[1] * sdx[k] + t.B[1] * sdy[k];
                o2[k] = t.A[2] * sdx[k] + t.B[2] * sdy[k];
                dz[k] = static_cast<double>(t.z.ax) * (sdx[k] / 256.0) + static_cast<double>(t.z.ay) * (sdy[k] / 256.0);
            }
        }
        const int64_t stepX0 = t.A[0] * 2 * kOne, stepX1 = t.A[1] * 2 * kOne, stepX2 = t.A[2] * 2 * kOne;
        const double zStepX = 2.0 * t.z.ax;
        for (int32_t qy = y0; qy <= y1; qy += 2) {
            const int64_t ox = int64_t{x0} * kOne, oy = int64_t{qy} * kOne;
            int64_t e0 = t.A[0] * ox + t.B[0] * oy + t.C[0];
            int64_t e1 = t.A[1] * ox + t.B[1] * oy + t.C[1];
            int64_t e2 = t.A[2] * ox + t.B[2] * oy + t.C[2];
            double zq = static_cast<double>(t.z.a0) + static_cast<double>(t.z.ax) * x0 + static_cast<double>(t.z.ay) * qy;
            const bool rowEdge = qy < t.minY || qy + 1 > t.maxY;
            for (int32_t qx = x0; qx <= x1; qx += 2, e0 += stepX0, e1 += stepX1, e2 += stepX2, zq += zStepX) {
                uint32_t cover = 0;
                for (uint32_t p = 0; p < 4; ++p) {
                    for (uint32_t si = 0; si < S; ++si) {
                        const uint32_t k = p * 4 + si;
                        if (((e0 + o0[k]) | (e1 + o1[k]) | (e2 + o2[k])) >= 0) cover |= 1u << k;
                    }
                }
                if (!cover) continue;
                // Pixels outside the triangle's (scissored) bounds are not covered.
                if (rowEdge || qx < t.minX || qx + 1 > t.maxX) {
                    for (uint32_t p = 0; p < 4; ++p) {
                        const int32_t px = qx + static_cast<int32_t>(p & 1), py = qy + static_cast<int32_t>(p >> 1);
                        if (px < t.minX || px > t.maxX || py < t.minY || py > t.maxY) cover &= ~(0xFu << (p * 4));
                    }
                    if (!cover) continue;
                }
                if (rejected) {
                    const uint64_t block = zcull::blockBit(qx, qy, tx0, ty0);
                    if (rejected & block) {
                        st.zcullRejected += popcount32(cover);
                        continue;
                    }
                }
                uint8_t* zrow = needZeta ? rc.zeta + static_cast<size_t>(qy) * syCount * zStride + static_cast<size_t>(qx) * sxCount * 4 : nullptr;
                auto zsAt = [&](uint32_t k) { return reinterpret_cast<uint32_t*>(zrow + srow[k] * zStride + scol[k] * 4); };

                // Per-sample depth and the early tests in hardware order.
                uint32_t depth[16];
                uint32_t live = 0;
                for (uint32_t bit = cover; bit; bit &= bit - 1) {
                    const uint32_t k = static_cast<uint32_t>(std::countr_zero(bit));
                    ++tested;
                    const double z = zq + dz[k];
                    if (!(z >= 0.0 && z <= 1.0)) continue;  // outside [0, 1]: the depth clip
                    depth[k] = depth24(z);
                    if (s.depthBounds && !depthBoundsPass(rc, *zsAt(k))) {
                        ++st.rejectedDepthBounds;
                        continue;
                    }
                    live |= 1u << k;
                }
                if (!live) continue;
                if (zcullTrack) dirty |= zcull::blockBit(qx, qy, tx0, ty0);

                uint32_t pass = live;
                if (rc.earlyZ && needZeta) {
                    pass = 0;
                    if (plainDepth) {
                        for (uint32_t bit = live; bit; bit &= bit - 1) {
                            const uint32_t k = static_cast<uint32_t>(std::countr_zero(bit));
                            uint32_t* zs = zsAt(k);
                            const uint32_t stored = *zs;
                            if (compareFunc(s.depthFunc, depth[k], stored >> 8)) {
                                if (s.depthWrite) *zs = (depth[k] << 8) | (stored & 0xFF), ++st.depthWrites;
                                pass |= 1u << k;
                            } else {
                                ++st.rejectedDepth;
                            }
                        }
                    } else {
                        for (uint32_t bit = live; bit; bit &= bit - 1) {
                            const uint32_t k = static_cast<uint32_t>(std::countr_zero(bit));
                            if (depthStencil(rc, zsAt(k), depth[k], t.front, st)) pass |= 1u << k;
                        }
                    }
                    if (!pass) continue;
                }

                if (rc.program) {
                    q.covered = 0;
                    const VaryingPlanes* pl = triPlanes + t.planes;
                    for (uint32_t p = 0; p < 4; ++p) {
                        if ((pass >> (p * 4)) & 0xF) q.covered |= static_cast<uint8_t>(1u << p);
                        const float fx = static_cast<float>(qx + static_cast<int32_t>(p & 1)) + 0.5f;
                        const float fy = static_cast<float>(qy + static_cast<int32_t>(p >> 1)) + 0.5f;
                        q.x[p] = fx;
                        q.y[p] = fy;
                        q.z[p] = t.z.at(fx, fy);
                        const float w = 1.0f / t.invW.at(fx, fy);
                        for (uint32_t k = 0; k < rc.varyings; ++k)
                            for (int c = 0; c < 4; ++c) q.varyings[k][c][p] = pl[k].at(c, fx, fy) * w;
                    }
                    q.frontFacing = t.front;
                    q.kill = 0;
                    rc.program->fn(q);
                    st.fragmentsShaded += 4;
                    if (q.kill) {
                        for (uint32_t p = 0; p < 4; ++p) {
                            if (!(q.kill & (1u << p))) continue;
                            for (uint32_t b = (pass >> (p * 4)) & 0xFu; b; b &= b - 1) ++st.rejectedKill;
                            pass &= ~(0xFu << (p * 4));
                        }
                    }
                }

                if (!rc.earlyZ && needZeta) {
                    const uint32_t before = pass;
                    pass = 0;
                    for (uint32_t bit = before; bit; bit &= bit - 1) {
                        const uint32_t k = static_cast<uint32_t>(std::countr_zero(bit));
                        if (depthStencil(rc, zsAt(k), depth[k], t.front, st)) pass |= 1u << k;
                    }
                }
                if (!pass) continue;
                for (uint32_t b = pass; b; b &= b - 1) ++passedCount;

                if (!rc.program) continue;  // the null program writes no colour
                for (uint32_t tgi = 0; tgi < 4; ++tgi) {
                    const Target& tg = rc.targets[tgi];
                    if (!tg.enabled || !tg.mask) continue;
                    uint8_t* crow = tg.base + static_cast<size_t>(qy) * syCount * tg.pitch + static_cast<size_t>(qx) * sxCount * rc.colorBytes;
                    const bool fast = !tg.blend && tg.mask == 0xF && rc.colorBytes == 4 &&
                                      (rc.colorFormat == g::SurfaceColorFormat::A8R8G8B8 ||
                                       rc.colorFormat == g::SurfaceColorFormat::X8R8G8B8_Z8R8G8B8 ||
                                       rc.colorFormat == g::SurfaceColorFormat::X8R8G8B8_O8R8G8B8);
                    uint32_t packed[4];
                    if (fast) {
                        for (uint32_t p = 0; p < 4; ++p) {
                            if (!((pass >> (p * 4)) & 0xF)) continue;
                            const float c[4] = {q.color[tgi][0][p], q.color[tgi][1][p], q.color[tgi][2][p], q.color[tgi][3][p]};
                            packed[p] = packArgb8(c);
                        }
                    }
                    for (uint32_t bit = pass; bit; bit &= bit - 1) {
                        const uint32_t k = static_cast<uint32_t>(std::countr_zero(bit));
                        const uint32_t p = k >> 2;
                        uint8_t* dst = crow + srow[k] * tg.pitch + scol[k] * rc.colorBytes;
                        ++ropWrites;
                        if (fast) {
                            std::memcpy(dst, &packed[p], 4);
                            continue;
                        }
                        float src[4] = {q.color[tgi][0][p], q.color[tgi][1][p], q.color[tgi][2][p], q.color[tgi][3][p]};
                        if (tg.blend && rc.blendMode != BlendMode::kGeneric && rc.colorBytes == 4 && rc.colorFormat != g::SurfaceColorFormat::F_X32) {
                            // Additive light accumulation and alpha blending on 8-bit targets: the frame's common cases.
                            uint32_t dv;
                            std::memcpy(&dv, dst, 4);
                            const float d[4] = {unorm8(dv >> 16), unorm8(dv >> 8), unorm8(dv), unorm8(dv >> 24)};
                            float r[4];
                            if (rc.blendMode == BlendMode::kAdditive) {
                                for (int c = 0; c < 4; ++c) r[c] = src[c] + d[c];
                            } else {
                                const float al = src[3];
                                for (int c = 0; c < 4; ++c) r[c] = src[c] * al + d[c] * (1 - al);
                            }
                            writeColor(rc.colorFormat, dst, r, tg.mask);
                        } else if (tg.blend) {
                            float d[4], sf[4], df[4], sfa[4], dfa[4], r[4];
                            readColor(rc.colorFormat, dst, d);
                            blendFactor(s.blendSrcRgb, src, d, rc.blendConstant, sf);
                            blendFactor(s.blendDstRgb, src, d, rc.blendConstant, df);
                            blendFactor(s.blendSrcA, src, d, rc.blendConstant, sfa);
                            blendFactor(s.blendDstA, src, d, rc.blendConstant, dfa);
                            for (int c = 0; c < 3; ++c) r[c] = blendEquation(s.blendEqRgb, src[c], sf[c], d[c], df[c]);
                            r[3] = blendEquation(s.blendEqA, src[3], sfa[3], d[3], dfa[3]);
                            writeColor(rc.colorFormat, dst, r, tg.mask);
                        } else {
                            writeColor(rc.colorFormat, dst, src, tg.mask);
                        }
                    }
                }
            }
        }
    });
    st.samplesTested += tested;
    st.samplesPassed += passedCount;
    st.ropWrites += ropWrites;
    if (dirty) zcull::refreshBlocks(*zc, rc.zeta, tileX, tileY, dirty);
}

uint32_t rgbaMaskFromColorMask(uint32_t m) {  // SET_COLOR_MASK: B bit 0, G 8, R 16, A 24
    return ((m >> 16) & 1u) | (((m >> 8) & 1u) << 1) | ((m & 1u) << 2) | (((m >> 24) & 1u) << 3);
}
uint32_t rgbaMaskFromMrt(uint32_t m, uint32_t target) {  // SET_COLOR_MASK_MRT: A R G B per target from bit 4
    const uint32_t b = m >> (4 * target);
    return ((b >> 1) & 1u) | (((b >> 2) & 1u) << 1) | (((b >> 3) & 1u) << 2) | ((b & 1u) << 3);
}

struct SurfaceBinding {
    std::array<Target, 4> targets{};
    uint8_t* zeta = nullptr;
    uint32_t zetaPitch = 0;
};

bool bindSurfaces(const DrawState& s, RsxMemory& mem, bool needColor, bool needZeta, SurfaceBinding& b, std::string* error) {
    const SurfaceState& sf = s.surface;
    const uint32_t rows = (sf.clipY + sf.clipH) * sf.samplesY();
    const uint32_t cols = (sf.clipX + sf.clipW) * sf.samplesX();
    if (needColor) {
        const uint32_t bpp = sf.colorBytes();
        if (bpp == 0) {
            *error = "surface colour format " + std::to_string(sf.colorFormat) + " is not supported";
            return false;
        }
        for (uint32_t i = 0; i < 4; ++i) {
            if (!(sf.targets & (1u << i))) continue;
            const uint32_t pitch = sf.colorPitch[i];
            if (pitch < uint64_t{cols} * bpp) {
                *error = "colour target " + std::to_string(i) + " pitch " + std::to_string(pitch) + " is smaller than a row";
                return false;
            }
            uint8_t* p = mem.translate(sf.colorLocation[i], sf.colorOffset[i], static_cast<size_t>(pitch) * rows);
            if (!p) {
                *error = "colour target " + std::to_string(i) + " at offset " + std::to_string(sf.colorOffset[i]) +
                         " does not fit in memory";
                return false;
            }
            b.targets[i].base = p;
            b.targets[i].pitch = pitch;
            b.targets[i].enabled = true;
        }
    }
    if (needZeta) {
        if (sf.depthFormat != g::SurfaceDepthFormat::Z24S8) {
            *error = "depth format " + std::to_string(sf.depthFormat) + " is not supported (Z24S8 only)";
            return false;
        }
        if (sf.zetaPitch < uint64_t{cols} * 4) {
            *error = "zeta pitch " + std::to_string(sf.zetaPitch) + " is smaller than a row";
            return false;
        }
        uint8_t* p = mem.translate(sf.zetaLocation, sf.zetaOffset, static_cast<size_t>(sf.zetaPitch) * rows);
        if (!p) {
            *error = "zeta buffer at offset " + std::to_string(sf.zetaOffset) + " does not fit in memory";
            return false;
        }
        b.zeta = p;
        b.zetaPitch = sf.zetaPitch;
    }
    return true;
}

void clipRect(const DrawState& s, int32_t& x0, int32_t& y0, int32_t& x1, int32_t& y1) {
    const SurfaceState& sf = s.surface;
    x0 = static_cast<int32_t>(std::max(sf.clipX, s.scissorX));
    y0 = static_cast<int32_t>(std::max(sf.clipY, s.scissorY));
    x1 = static_cast<int32_t>(std::min(sf.clipX + sf.clipW, s.scissorX + s.scissorW)) - 1;
    y1 = static_cast<int32_t>(std::min(sf.clipY + sf.clipH, s.scissorY + s.scissorH)) - 1;
}

}  // namespace

// One chunk of a draw's triangles, set up and binned by one task. A tile's triangles are its
// entries in every chunk, taken in chunk order: draw order without merging the chunks.
struct SetupChunk {
    std::vector<Triangle> tris;
    std::vector<VaryingPlanes> planes;
    std::vector<uint32_t> binStart;  // per tile, its first entry in binItems (tiles + 1 entries)
    std::vector<uint32_t> binItems;  // indices into tris, grouped by tile, in triangle order
    std::vector<uint32_t> binCursor;
    DrawStats stats;
};

// Per-draw buffers kept from draw to draw: their capacity is reused, so a draw allocates and
// first-touches (page-faults) nothing once the buffers have grown. Only the back end draws.
struct Rasterizer::Scratch {
    std::vector<uint32_t> elements, slot;
    std::vector<uint8_t> used;
    std::vector<std::pair<uint32_t, uint32_t>> jobs;  // (vertex index, output slot)
    std::vector<std::string> chunkErrors;
    std::vector<float> verts;                         // transformed vertices: position + varyings
    std::vector<std::array<uint32_t, 3>> triples;
    std::vector<SetupChunk> chunks;
    std::vector<uint32_t> work;
    std::vector<std::vector<BinRun>> runs;            // per raster worker
};

Rasterizer::Rasterizer(uint32_t threads, const std::string& name, RasterOptions options)
    : m_pool(threads, name), m_scratch(std::make_unique<Scratch>()), m_options(options), m_zcull(std::make_unique<zcull::Zcull>()) {}
Rasterizer::~Rasterizer() = default;

void Rasterizer::invalidateZcull() { m_zcull->invalidateAll(); }

void Rasterizer::memoryWritten(Location location, uint32_t offset, uint64_t bytes) { m_zcull->invalidateRange(location, offset, bytes); }

namespace {
// Colour writes into a zeta surface's memory make its ZCULL memory stale.
void forgetColorTargets(zcull::Zcull& z, const DrawState& s, const SurfaceBinding& sb) {
    const uint32_t rows = (s.surface.clipY + s.surface.clipH) * s.surface.samplesY();
    for (uint32_t i = 0; i < 4; ++i)
        if (sb.targets[i].enabled) z.invalidateRange(s.surface.colorLocation[i], s.surface.colorOffset[i], uint64_t{sb.targets[i].pitch} * rows);
}
}  // namespace

bool Rasterizer::draw(const DrawState& s, RsxMemory& mem, const ProgramRegistry& programs, DrawStats& stats,
                      std::string* error) {
    Scratch& scratch = *m_scratch;
    const VertexProgram* vp = programs.vertex(s.vertexProgram);
    if (!vp || !vp->fn) {
        *error = "no vertex program is registered at slot " + std::to_string(s.vertexProgram);
        return false;
    }
    // The fragment program descriptor, read now: SPU code may have patched its constants.
    const FragmentProgram* fp = nullptr;
    const float* fpConstants = nullptr;
    uint32_t fpCount = 0;
    if (s.hasFragmentProgram) {
        const uint8_t* d = mem.translate(s.programLocation, s.programOffset, 8);
        if (!d) {
            *error = "fragment program descriptor at " + std::to_string(s.programOffset) + " is outside memory";
            return false;
        }
        uint32_t id, count;
        std::memcpy(&id, d, 4);
        std::memcpy(&count, d + 4, 4);
        if (id != 0) {
            fp = programs.fragment(id);
            if (!fp || !fp->fn) {
                *error = "no fragment program is registered with id " + std::to_string(id);
                return false;
            }
            const uint8_t* c = count ? mem.translate(s.programLocation, s.programOffset + 8, size_t{count} * 16) : d;
            if (!c || count > 4096) {
                *error = "fragment program " + std::to_string(id) + ": " + std::to_string(count) + " constants do not fit in memory";
                return false;
            }
            fpConstants = reinterpret_cast<const float*>(c);
            fpCount = count;
        }
    }

    // Vertex arrays.
    std::array<BoundArray, kVertexAttributes> arrays{};
    uint32_t enabledMask = 0;
    for (uint32_t i = 0; i < kVertexAttributes; ++i) {
        const VertexArray& va = s.arrays[i];
        if (va.size == 0) continue;
        BoundArray& b = arrays[i];
        b.type = va.type;
        b.size = va.size;
        b.stride = va.stride;
        b.element = elementBytes(va.type, va.size);
        b.location = va.location;
        b.offset = uint64_t{va.offset} + s.baseOffset;
        enabledMask |= 1u << i;
    }

    // The element list (vertex indices in draw order; ~0u restarts the primitive).
    std::vector<uint32_t>& elements = scratch.elements;
    elements.clear();
    for (const DrawRange& r : s.ranges) {
        if (!s.indexed) {
            for (uint32_t i = 0; i < r.count; ++i) elements.push_back(r.first + i);
            continue;
        }
        const uint32_t size = s.indexType == g::IndexType::U16 ? 2 : 4;
        const uint8_t* p = mem.translate(s.indexLocation, s.indexOffset + r.first * size, size_t{r.count} * size);
        if (!p) {
            *error = "index range is outside memory";
            return false;
        }
        const size_t at = elements.size();
        elements.resize(at + r.count);
        uint32_t* out = elements.data() + at;
        for (uint32_t i = 0; i < r.count; ++i) {
            uint32_t v = 0;
            if (size == 2) {
                uint16_t h;
                std::memcpy(&h, p + 2 * i, 2);
                v = h;
            } else {
                std::memcpy(&v, p + 4 * i, 4);
            }
            out[i] = s.restartEnable && v == s.restartIndex ? ~0u : v + s.baseIndex;
        }
    }

    // Transform: indexed draws transform each distinct vertex once when the index range is dense.
    // Transformed vertices keep the position and the varyings setup interpolates.
    const uint32_t varyings = std::min(std::max(vp->varyings, fp ? fp->varyings : 0u), kMaxVaryings);
    const TransformedLayout layout = TransformedLayout::of(varyings);
    const size_t vertexFloats = layout.floats;
    std::vector<uint32_t>& slot = scratch.slot;
    slot.resize(elements.size());
    {
        uint32_t lo = UINT32_MAX, hi = 0;
        for (uint32_t e : elements)
            if (e != ~0u) lo = std::min(lo, e), hi = std::max(hi, e);
        const bool dense = s.indexed && lo <= hi && uint64_t{hi - lo} + 1 <= 2 * uint64_t{elements.size()} + 64;
        const float* constants = s.constants ? s.constants->data() : nullptr;
        std::vector<float> zeros;
        if (!constants) {
            zeros.assign(kTransformConstants * 4, 0.0f);
            constants = zeros.data();
        }
        std::vector<std::pair<uint32_t, uint32_t>>& jobs = scratch.jobs;
        jobs.clear();
        size_t slots;
        if (dense) {
            slots = size_t{hi - lo} + 1;
            std::vector<uint8_t>& used = scratch.used;
            used.assign(slots, 0);
            for (uint32_t e : elements)
                if (e != ~0u) used[e - lo] = 1;
            for (uint32_t v = lo; v <= hi; ++v)
                if (used[v - lo]) jobs.emplace_back(v, v - lo);
            for (size_t i = 0; i < elements.size(); ++i) slot[i] = elements[i] == ~0u ? ~0u : elements[i] - lo;
        } else {
            slots = elements.size();
            for (size_t i = 0; i < elements.size(); ++i) {
                slot[i] = elements[i] == ~0u ? ~0u : static_cast<uint32_t>(i);
                if (elements[i] != ~0u) jobs.emplace_back(elements[i], static_cast<uint32_t>(i));
            }
        }
        scratch.verts.resize(slots * vertexFloats);
        float* verts = scratch.verts.data();
        // Each array's bytes for the whole vertex range, checked once: when the range is inside
        // memory every vertex is, and is read straight from it; otherwise each vertex is checked
        // (and the first one outside names the error).
        std::array<const uint8_t*, kVertexAttributes> direct{};
        if (lo <= hi) {
            for (uint32_t i = 0; i < kVertexAttributes; ++i) {
                if (!(enabledMask & (1u << i))) continue;
                const BoundArray& b = arrays[i];
                const uint64_t first = b.offset + uint64_t{lo} * b.stride, end = b.offset + uint64_t{hi} * b.stride + b.element;
                if (first <= UINT32_MAX && end > first)
                    direct[i] = mem.translate(b.location, static_cast<uint32_t>(first), static_cast<size_t>(end - first));
            }
        }
        auto fetch = [&](uint32_t index, VertexIn& in, std::string* fetchError) -> bool {
            for (uint32_t i = 0; i < kVertexAttributes; ++i) {
                if (!(enabledMask & (1u << i))) {
                    in.attr[i][0] = in.attr[i][1] = in.attr[i][2] = 0;
                    in.attr[i][3] = 1;
                    continue;
                }
                const BoundArray& b = arrays[i];
                const uint8_t* p;
                if (direct[i]) {
                    p = direct[i] + uint64_t{index - lo} * b.stride;
                } else {
                    const uint64_t addr = b.offset + uint64_t{index} * b.stride;
                    p = addr <= UINT32_MAX ? mem.translate(b.location, static_cast<uint32_t>(addr), b.element) : nullptr;
                    if (!p) {
                        *fetchError = "vertex " + std::to_string(index) + " of attribute " + std::to_string(i) + " is outside memory";
                        return false;
                    }
                }
                decodeAttribute(b, p, in.attr[i]);
            }
            return true;
        };
        // (vertex index, output slot) pairs, transformed in parallel chunks.
        constexpr size_t kVertexChunk = 4096;
        const size_t chunks = (jobs.size() + kVertexChunk - 1) / kVertexChunk;
        std::vector<std::string>& chunkErrors = scratch.chunkErrors;
        chunkErrors.assign(chunks, std::string());
        auto transform = [&](uint32_t c, uint32_t) {
            VertexIn in;
            VertexOut out;
            const size_t a0 = c * kVertexChunk, a1 = std::min(jobs.size(), a0 + kVertexChunk);
            for (size_t i = a0; i < a1; ++i) {
                if (!fetch(jobs[i].first, in, &chunkErrors[c])) return;
                std::memset(&out, 0, sizeof out);  // what the program leaves unwritten reads as 0
                vp->fn(in, constants, out);
                float* v = verts + jobs[i].second * vertexFloats;
                std::memcpy(v, out.position, sizeof out.position);
                std::memcpy(v + 12, out.varyings, varyings * sizeof out.varyings[0]);
                layout.complete(s, v);
            }
        };
        if (chunks <= 1) {
            for (uint32_t c = 0; c < chunks; ++c) transform(c, 0);
        } else {
            m_pool.run(static_cast<uint32_t>(chunks), transform);
        }
        for (const std::string& e : chunkErrors) {
            if (!e.empty()) {
                *error = e;  // the first failing chunk in vertex order
                return false;
            }
        }
        stats.vertices += jobs.size();
    }

    // Surfaces.
    const bool needZeta = s.depthTest || s.stencilTest || s.depthBounds;
    SurfaceBinding sb;
    if (!bindSurfaces(s, mem, fp != nullptr, needZeta, sb, error)) return false;

    // Setup.
    SetupContext sc;
    sc.s = &s;
    sc.varyings = varyings;
    clipRect(s, sc.clipMinX, sc.clipMinY, sc.clipMaxX, sc.clipMaxY);
    sc.gbx = 1.0f + kGuardBand / std::max(std::fabs(s.viewportScale[0]), 1.0f);
    sc.gby = 1.0f + kGuardBand / std::max(std::fabs(s.viewportScale[1]), 1.0f);
    if (sc.clipMinX > sc.clipMaxX || sc.clipMinY > sc.clipMaxY) return true;

    // Primitive assembly into vertex triples, restarting at ~0u.
    std::vector<std::array<uint32_t, 3>>& triples = scratch.triples;
    triples.clear();
    if (s.primitive == g::Primitive::TRIANGLES) triples.reserve(slot.size() / 3);
    auto tri = [&](uint32_t a, uint32_t b, uint32_t c) {
        if (a == ~0u || b == ~0u || c == ~0u) return;
        triples.push_back({a, b, c});
    };
    size_t start = 0;
    while (start < slot.size()) {
        size_t end = start;
        while (end < slot.size() && slot[end] != ~0u) ++end;
        const size_t n = end - start;
        const uint32_t* v = slot.data() + start;
        switch (s.primitive) {
            case g::Primitive::TRIANGLES:
                for (size_t i = 0; i + 2 < n; i += 3) tri(v[i], v[i + 1], v[i + 2]);
                break;
            case g::Primitive::TRIANGLE_STRIP:
                for (size_t i = 0; i + 2 < n; ++i) {
                    if (i % 2 == 0) tri(v[i], v[i + 1], v[i + 2]);
                    else tri(v[i + 1], v[i], v[i + 2]);
                }
                break;
            case g::Primitive::TRIANGLE_FAN:
            case g::Primitive::POLYGON:
                for (size_t i = 1; i + 1 < n; ++i) tri(v[0], v[i], v[i + 1]);
                break;
            case g::Primitive::QUADS:
                for (size_t i = 0; i + 3 < n; i += 4) {
                    tri(v[i], v[i + 1], v[i + 2]);
                    tri(v[i], v[i + 2], v[i + 3]);
                }
                break;
            case g::Primitive::QUAD_STRIP:
                for (size_t i = 0; i + 3 < n; i += 2) {
                    tri(v[i], v[i + 1], v[i + 3]);
                    tri(v[i], v[i + 3], v[i + 2]);
                }
                break;
            default: break;  // points and lines are not rasterized
        }
        start = end + 1;
    }

    // Setup and binning into 64×64 tiles, in parallel chunks of triples. Each chunk keeps its own
    // triangles and bins; a tile reads the chunks in order, so the triangle order — and the
    // image — does not depend on threads.
    const uint32_t tilesX = (static_cast<uint32_t>(sc.clipMaxX) / kTileSize) + 1;
    const uint32_t tilesY = (static_cast<uint32_t>(sc.clipMaxY) / kTileSize) + 1;
    const uint32_t tiles = tilesX * tilesY;
    constexpr size_t kSetupChunk = 2048;
    const size_t chunks = (triples.size() + kSetupChunk - 1) / kSetupChunk;
    if (scratch.chunks.size() < chunks) scratch.chunks.resize(chunks);
    const float* verts = scratch.verts.data();
    auto setupChunk = [&](uint32_t c, uint32_t) {
        SetupChunk& chunk = scratch.chunks[c];
        chunk.tris.clear();
        chunk.planes.clear();
        chunk.stats = DrawStats{};
        SetupContext local = sc;
        local.out = &chunk.tris;
        local.planes = &chunk.planes;
        local.stats = &chunk.stats;
        const size_t lo = c * kSetupChunk, hi = std::min(triples.size(), lo + kSetupChunk);
        local.out->reserve(hi - lo);
        local.planes->reserve((hi - lo) * sc.varyings);
        for (size_t i = lo; i < hi; ++i) {
            const float* v[3];
            for (int k = 0; k < 3; ++k) v[k] = verts + triples[i][k] * vertexFloats;
            processTriangle(local, layout, v);
        }
        // Counting sort of the triangles by tile (stable: triangle order within a tile).
        std::vector<uint32_t>& first = chunk.binStart;
        first.assign(size_t{tiles} + 1, 0);
        for (const Triangle& t : chunk.tris)
            for (uint32_t ty = static_cast<uint32_t>(t.minY) / kTileSize; ty <= static_cast<uint32_t>(t.maxY) / kTileSize; ++ty)
                for (uint32_t tx = static_cast<uint32_t>(t.minX) / kTileSize; tx <= static_cast<uint32_t>(t.maxX) / kTileSize; ++tx)
                    ++first[ty * tilesX + tx + 1];
        for (uint32_t i = 0; i < tiles; ++i) first[i + 1] += first[i];
        chunk.binCursor.assign(first.begin(), first.end() - 1);
        chunk.binItems.resize(first[tiles]);
        for (uint32_t i = 0; i < chunk.tris.size(); ++i) {
            const Triangle& t = chunk.tris[i];
            for (uint32_t ty = static_cast<uint32_t>(t.minY) / kTileSize; ty <= static_cast<uint32_t>(t.maxY) / kTileSize; ++ty)
                for (uint32_t tx = static_cast<uint32_t>(t.minX) / kTileSize; tx <= static_cast<uint32_t>(t.maxX) / kTileSize; ++tx)
                    chunk.binItems[chunk.binCursor[ty * tilesX + tx]++] = i;
        }
    };
    if (chunks <= 1) {
        for (uint32_t c = 0; c < chunks; ++c) setupChunk(c, 0);
    } else {
        m_pool.run(static_cast<uint32_t>(chunks), setupChunk);
    }
    size_t totalTris = 0;
    for (size_t c = 0; c < chunks; ++c) {
        stats.add(scratch.chunks[c].stats);
        totalTris += scratch.chunks[c].tris.size();
    }
    if (totalTris == 0) return true;

    std::vector<uint32_t>& work = scratch.work;
    work.clear();
    for (uint32_t i = 0; i < tiles; ++i) {
        for (size_t c = 0; c < chunks; ++c) {
            const SetupChunk& chunk = scratch.chunks[c];
            if (chunk.binStart[i + 1] != chunk.binStart[i]) {
                work.push_back(i);
                break;
            }
        }
    }

    RasterContext rc;
    rc.s = &s;
    rc.pattern = &patternFor(s.surface.samples());
    rc.program = fp;
    rc.fpConstants = fpConstants;
    rc.fpConstantCount = fpCount;
    rc.varyings = fp ? std::min(fp->varyings, kMaxVaryings) : 0;
    rc.colorFormat = s.surface.colorFormat;
    rc.colorBytes = s.surface.colorBytes();
    rc.targets = sb.targets;
    for (uint32_t i = 0; i < 4; ++i) {
        rc.targets[i].blend = s.blend[i];
        rc.targets[i].mask = i == 0 ? rgbaMaskFromColorMask(s.colorMask) : rgbaMaskFromMrt(s.colorMaskMrt, i);
    }
    rc.zeta = sb.zeta;
    rc.zetaPitch = sb.zetaPitch;
    rc.earlyZ = !(fp && fp->mayKill);
    rc.dbMin = static_cast<uint32_t>(std::lround(std::clamp(s.depthBoundsMin, 0.0f, 1.0f) * kDepthMax));
    rc.dbMax = static_cast<uint32_t>(std::lround(std::clamp(s.depthBoundsMax, 0.0f, 1.0f) * kDepthMax));
    {
        namespace bf = g::BlendFactor;
        const bool add = s.blendEqRgb == g::BlendEquation::FUNC_ADD && s.blendEqA == g::BlendEquation::FUNC_ADD;
        if (add && s.blendSrcRgb == bf::ONE && s.blendDstRgb == bf::ONE && s.blendSrcA == bf::ONE && s.blendDstA == bf::ONE)
            rc.blendMode = BlendMode::kAdditive;
        else if (add && s.blendSrcRgb == bf::SRC_ALPHA && s.blendDstRgb == bf::ONE_MINUS_SRC_ALPHA && s.blendSrcA == bf::SRC_ALPHA &&
                 s.blendDstA == bf::ONE_MINUS_SRC_ALPHA)
            rc.blendMode = BlendMode::kAlpha;
    }
    rc.blendConstant[0] = unorm8(s.blendColor >> 16);
    rc.blendConstant[1] = unorm8(s.blendColor >> 8);
    rc.blendConstant[2] = unorm8(s.blendColor);
    rc.blendConstant[3] = unorm8(s.blendColor >> 24);
    rc.surfaceMaxX = static_cast<int32_t>(s.surface.clipX + s.surface.clipW) - 1;
    rc.surfaceMaxY = static_cast<int32_t>(s.surface.clipY + s.surface.clipH) - 1;
    const bool fast = !m_options.generalOnly && fastPathApplies(rc);
    zcull::DrawPlan zplan;
    if (m_options.zcull) {
        if (fp) forgetColorTargets(*m_zcull, s, sb);
        if (needZeta) zplan = zcull::makePlan(s, m_zcull->bind(s.surface), s.zcullEnable, rc.dbMin, rc.dbMax);
        if (zplan.any()) rc.zcull = &zplan;
    }

    // Textures: validated once here, then copied per raster thread (each keeps its own tap count).
    QuadTextures bound;
    if (fp) {
        for (uint32_t u = 0; u < 16; ++u) {
            if (!s.textures[u].enabled) continue;
            if (!bound.units[u].bind(s.textures[u], mem, error)) return false;  // the error names the unit
        }
    }
    const uint32_t workers = m_pool.threads();
    std::vector<QuadTextures> perWorker(workers, bound);
    std::vector<DrawStats> perWorkerStats(workers);
    if (scratch.runs.size() < workers) scratch.runs.resize(workers);
    m_pool.run(static_cast<uint32_t>(work.size()), [&](uint32_t task, uint32_t worker) {
        const uint32_t tile = work[task];
        std::vector<BinRun>& runs = scratch.runs[worker];
        runs.clear();
        for (size_t c = 0; c < chunks; ++c) {
            const SetupChunk& chunk = scratch.chunks[c];
            const uint32_t b = chunk.binStart[tile], e = chunk.binStart[tile + 1];
            if (b != e) runs.push_back({chunk.tris.data(), chunk.planes.data(), chunk.binItems.data() + b, chunk.binItems.data() + e});
        }
        if (fast) rasterTileFast(rc, runs.data(), runs.size(), tile % tilesX, tile / tilesX, perWorker[worker], perWorkerStats[worker]);
        else rasterTile(rc, runs.data(), runs.size(), tile % tilesX, tile / tilesX, perWorker[worker], perWorkerStats[worker]);
    });
    for (uint32_t w = 0; w < workers; ++w) {
        stats.add(perWorkerStats[w]);
        for (const TextureSampler& t : perWorker[w].units) stats.textureTaps += t.taps();
    }
    return true;
}

bool Rasterizer::clear(const DrawState& s, RsxMemory& mem, DrawStats& stats, std::string* error) {
    const bool color = (s.clearMask & 0xF0u) != 0;
    const bool zs = (s.clearMask & 0x3u) != 0;
    SurfaceBinding sb;
    if (!bindSurfaces(s, mem, color, zs, sb, error)) return false;
    int32_t x0, y0, x1, y1;
    clipRect(s, x0, y0, x1, y1);
    if (x0 > x1 || y0 > y1) return true;
    const SurfaceState& sf = s.surface;
    const uint32_t sx = sf.samplesX(), sy = sf.samplesY();
    if (color && m_options.zcull) forgetColorTargets(*m_zcull, s, sb);
    if (color) {
        // CLEAR_SURFACE R/G/B/A bits 4..7; the clear value is A8R8G8B8.
        const uint32_t mask = ((s.clearMask >> 4) & 1u) | (((s.clearMask >> 5) & 1u) << 1) |
                              (((s.clearMask >> 6) & 1u) << 2) | (((s.clearMask >> 7) & 1u) << 3);
        const float value[4] = {unorm8(s.clearColor >> 16), unorm8(s.clearColor >> 8), unorm8(s.clearColor),
                                unorm8(s.clearColor >> 24)};
        const uint32_t bpp = sf.colorBytes();
        uint8_t texel[16];
        writeColor(sf.colorFormat, texel, value, 0xF);
        const uint32_t n = static_cast<uint32_t>(x1 - x0 + 1) * sx;
        std::vector<uint8_t> rowImage;  // a whole cleared row, copied into every row
        if (mask == 0xF) {
            rowImage.resize(size_t{n} * bpp);
            for (uint32_t i = 0; i < n; ++i) std::memcpy(rowImage.data() + size_t{i} * bpp, texel, bpp);
        }
        for (const Target& t : sb.targets) {
            if (!t.enabled) continue;
            for (uint32_t row = static_cast<uint32_t>(y0) * sy; row < static_cast<uint32_t>(y1 + 1) * sy; ++row) {
                uint8_t* p = t.base + static_cast<size_t>(row) * t.pitch + static_cast<size_t>(x0) * sx * bpp;
                if (mask == 0xF) {
                    std::memcpy(p, rowImage.data(), rowImage.size());
                } else {
                    for (uint32_t i = 0; i < n; ++i, p += bpp) writeColor(sf.colorFormat, p, value, mask);
                }
                stats.clearedBytes += uint64_t{n} * bpp;
            }
        }
    }
    if (zs) {
        const bool clearZ = s.clearMask & 1u, clearS = s.clearMask & 2u;
        const uint32_t stencilMask = clearS ? s.front.writeMask : 0;
        const uint32_t keep = (clearZ ? 0u : 0xFFFFFF00u) | (~stencilMask & 0xFFu);
        const uint32_t value = s.clearDepthStencil & ~keep;
        for (uint32_t row = static_cast<uint32_t>(y0) * sy; row < static_cast<uint32_t>(y1 + 1) * sy; ++row) {
            uint32_t* p = reinterpret_cast<uint32_t*>(sb.zeta + static_cast<size_t>(row) * sb.zetaPitch) + static_cast<size_t>(x0) * sx;
            const uint32_t n = static_cast<uint32_t>(x1 - x0 + 1) * sx;
            for (uint32_t i = 0; i < n; ++i) p[i] = (p[i] & keep) | value;
            stats.clearedBytes += uint64_t{n} * 4;
        }
        if (m_options.zcull) m_zcull->cleared(sf, sb.zeta, x0, y0, x1, y1, clearZ, stencilMask, value);
    }
    return true;
}

}  // namespace cf::gpu
