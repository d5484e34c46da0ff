#include "setup.h"

#include <algorithm>

#include "cmdbuf/method.h"

namespace cf::gpu::raster {

namespace g = cmdbuf::gcm;

namespace {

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

}  // namespace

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

}  // namespace cf::gpu::raster
