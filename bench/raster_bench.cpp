#include "bench/raster_bench.h"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <memory>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "cmdbuf/gcm.h"
#include "cmdbuf/writer.h"
#include "gpu_emu/programs.h"
#include "gpu_emu/rsx.h"
#include "raster_scene.h"

namespace cf::bench {
namespace {

namespace a = cmdbuf::args;
namespace g = cmdbuf::gcm;
using cmdbuf::Method;
using namespace cf::gpu;

using scene::kW;
using scene::kH;

// Local memory layout.
constexpr uint32_t kRt[4] = {0x0000000, 0x0400000, 0x0800000, 0x0C00000};        // 1x targets (3.5 MiB each)
constexpr uint32_t kZeta = 0x1000000;
constexpr uint32_t kRtMsaa[4] = {0x2000000, 0x2E80000, 0x3D00000, 0x4B80000};   // 4x targets (14 MiB each)
constexpr uint32_t kZetaMsaa = 0x5A00000;
constexpr uint32_t kResolve[4] = {0x6880000, 0x6C80000, 0x7080000, 0x7480000};
constexpr uint32_t kSunOut = 0x7880000;
constexpr uint32_t kShadowMap = 0x7D00000;  // 2048² D24S8 (16 MiB)
constexpr uint32_t kPrograms = 0x8D00000;
constexpr uint32_t kGeometry = 0x9000000;   // vertices and indices from here (up to 256 MiB)

enum Program : uint32_t { kFpGbuffer = 1, kFpSun = 2, kFpSunPcf = 3, kFpLight = 4 };
enum VertexSlot : uint32_t { kVpGrid = 0, kVpFullscreen = 1, kVpSphere = 2 };

// ---- programs ---------------------------------------------------------------------------------

// Constants: 0..3 the model-view-projection rows, 4..6 the view rotation rows.
void vpGrid(const VertexIn& in, const float* c, VertexOut& out) {
    const float* p = in.attr[0];
    for (int r = 0; r < 4; ++r) out.position[r] = c[r * 4] * p[0] + c[r * 4 + 1] * p[1] + c[r * 4 + 2] * p[2] + c[r * 4 + 3];
    const float* n = in.attr[1];
    for (int r = 0; r < 3; ++r) out.varyings[0][r] = c[16 + r * 4] * n[0] + c[16 + r * 4 + 1] * n[1] + c[16 + r * 4 + 2] * n[2];
    out.varyings[0][3] = 0;
    out.varyings[1][0] = in.attr[2][0];
    out.varyings[1][1] = in.attr[2][1];
    out.varyings[1][2] = out.varyings[1][3] = 0;
}

// The G-buffer: RT0 ambient light + intensity, RT1 normal.xy, RT2 specular constants, RT3 albedo.
void fpGbuffer(FragmentQuad& q) {
    for (int p = 0; p < 4; ++p) {
        const float u = q.varyings[1][0][p], v = q.varyings[1][1][p];
        const float checker = (static_cast<int>(std::floor(u * 16)) + static_cast<int>(std::floor(v * 16))) & 1 ? 0.8f : 0.35f;
        const float albedo[3] = {checker, checker * (0.5f + 0.5f * u), checker * (0.5f + 0.5f * v)};
        for (int c = 0; c < 3; ++c) {
            q.color[0][c][p] = albedo[c] * 0.15f;
            q.color[3][c][p] = albedo[c];
        }
        q.color[0][3][p] = 0.1f;
        q.color[1][0][p] = q.varyings[0][0][p] * 0.5f + 0.5f;
        q.color[1][1][p] = q.varyings[0][1][p] * 0.5f + 0.5f;
        q.color[1][2][p] = 0;
        q.color[1][3][p] = 1;
        for (int c = 0; c < 4; ++c) q.color[2][c][p] = q.constants[c];
        q.color[3][3][p] = 1;
    }
}

void vpFullscreen(const VertexIn& in, const float*, VertexOut& out) {
    out.position[0] = in.attr[0][0];
    out.position[1] = in.attr[0][1];
    out.position[2] = 0;
    out.position[3] = 1;
    out.varyings[0][0] = in.attr[0][0] * 0.5f + 0.5f;
    out.varyings[0][1] = 0.5f - in.attr[0][1] * 0.5f;
    out.varyings[0][2] = out.varyings[0][3] = 0;
}

// Sun constants: 0 light direction (view), 1 light colour, 2 inverse projection (x, y scale; z, w
// depth terms), 3..6 view -> shadow map rows.
inline void sunShade(FragmentQuad& q, bool pcf) {
    float rt1[4][4], rt2[4][4], rt3[4][4], depth[4][4];
    const float* u = q.varyings[0][0];
    const float* v = q.varyings[0][1];
    quadSample(q, 1, u, v, rt1);
    quadSample(q, 2, u, v, rt2);
    quadSample(q, 3, u, v, rt3);
    quadSample(q, 4, u, v, depth);
    const float* L = q.constants;
    const float* col = q.constants + 4;
    const float* ip = q.constants + 8;
    float shadow[4] = {1, 1, 1, 1};
    float pos[4][3];
    for (int p = 0; p < 4; ++p) {
        const float zn = depth[p][0] * 2 - 1;
        const float vz = ip[3] / (zn + ip[2]);  // view z from depth
        pos[p][0] = (u[p] * 2 - 1) * ip[0] * -vz;
        pos[p][1] = (1 - v[p] * 2) * ip[1] * -vz;
        pos[p][2] = vz;
    }
    if (pcf) {
        static constexpr float kPoisson[12][2] = {{-0.326f, -0.406f}, {-0.840f, -0.074f}, {-0.696f, 0.457f}, {-0.203f, 0.621f},
                                                  {0.962f, -0.195f},  {0.473f, -0.480f},  {0.519f, 0.767f},  {0.185f, -0.893f},
                                                  {0.507f, 0.064f},   {0.896f, 0.412f},   {-0.322f, -0.933f}, {-0.792f, -0.598f}};
        const float* m = q.constants + 12;
        float su[4], sv[4], sz[4];
        for (int p = 0; p < 4; ++p) {
            su[p] = m[0] * pos[p][0] + m[1] * pos[p][1] + m[2] * pos[p][2] + m[3];
            sv[p] = m[4] * pos[p][0] + m[5] * pos[p][1] + m[6] * pos[p][2] + m[7];
            sz[p] = m[8] * pos[p][0] + m[9] * pos[p][1] + m[10] * pos[p][2] + m[11];
            shadow[p] = 0;
        }
        for (const auto& o : kPoisson) {
            float tu[4], tv[4], r[4];
            for (int p = 0; p < 4; ++p) tu[p] = su[p] + o[0] / 1024.0f, tv[p] = sv[p] + o[1] / 1024.0f;
            quadCompare(q, 5, tu, tv, sz, r);
            for (int p = 0; p < 4; ++p) shadow[p] += r[p] / 12.0f;
        }
    }
    for (int p = 0; p < 4; ++p) {
        float n[3] = {rt1[p][0] * 2 - 1, rt1[p][1] * 2 - 1, 0};
        n[2] = std::sqrt(std::max(0.0f, 1 - n[0] * n[0] - n[1] * n[1]));
        const float len = std::sqrt(pos[p][0] * pos[p][0] + pos[p][1] * pos[p][1] + pos[p][2] * pos[p][2]) + 1e-6f;
        const float V[3] = {-pos[p][0] / len, -pos[p][1] / len, -pos[p][2] / len};
        float H[3] = {L[0] + V[0], L[1] + V[1], L[2] + V[2]};
        const float hl = std::sqrt(H[0] * H[0] + H[1] * H[1] + H[2] * H[2]) + 1e-6f;
        for (float& h : H) h /= hl;
        const float ndl = std::max(0.0f, n[0] * L[0] + n[1] * L[1] + n[2] * L[2]);
        const float ndh = std::max(0.0f, n[0] * H[0] + n[1] * H[1] + n[2] * H[2]);
        const float ndv = std::max(1e-3f, n[0] * V[0] + n[1] * V[1] + n[2] * V[2]);
        const float rough = 0.2f + 0.6f * rt2[p][0], a2 = rough * rough * rough * rough;
        const float d = ndh * ndh * (a2 - 1) + 1;
        const float D = a2 / (3.14159265f * d * d);                                  // GGX
        const float k = rough * rough / 2, Gv = ndv / (ndv * (1 - k) + k), Gl = ndl / (ndl * (1 - k) + k);
        const float F = 0.04f + 0.96f * std::pow(1 - std::max(0.0f, V[0] * H[0] + V[1] * H[1] + V[2] * H[2]), 5.0f);
        const float spec = D * Gv * Gl * F / (4 * ndv * std::max(ndl, 1e-3f)) * rt2[p][1];
        for (int c = 0; c < 3; ++c) q.color[0][c][p] = (rt3[p][c] * ndl + spec * ndl) * col[c] * shadow[p];
        q.color[0][3][p] = 0;
    }
}
void fpSun(FragmentQuad& q) { sunShade(q, false); }
void fpSunPcf(FragmentQuad& q) { sunShade(q, true); }

// Sphere of radius 1 scaled by the light: constants 0..3 MVP rows, 7 light (view xyz, radius).
void vpSphere(const VertexIn& in, const float* c, VertexOut& out) {
    const float* p = in.attr[0];
    for (int r = 0; r < 4; ++r) out.position[r] = c[r * 4] * p[0] + c[r * 4 + 1] * p[1] + c[r * 4 + 2] * p[2] + c[r * 4 + 3];
}

// Point light: reads normal and albedo at the pixel, fake position from a constant depth plane.
void fpLight(FragmentQuad& q) {
    float u[4], v[4], rt1[4][4], rt3[4][4];
    for (int p = 0; p < 4; ++p) u[p] = q.x[p] / kW, v[p] = q.y[p] / kH;
    quadSample(q, 1, u, v, rt1);
    quadSample(q, 3, u, v, rt3);
    const float* light = q.constants;  // xyz in screen uv + depth, radius
    for (int p = 0; p < 4; ++p) {
        const float dx = (u[p] - light[0]) * 16, dy = (v[p] - light[1]) * 9;
        const float att = std::max(0.0f, 1 - (dx * dx + dy * dy) / (light[3] * light[3]));
        const float n = rt1[p][0] * 0.5f + 0.5f;
        for (int c = 0; c < 3; ++c) q.color[0][c][p] = rt3[p][c] * att * n * q.constants[4 + c];
        q.color[0][3][p] = 0;
    }
}

const ProgramRegistry& registry() {
    static const ProgramRegistry r = [] {
        ProgramRegistry p;
        p.addVertex(kVpGrid, {"grid", vpGrid, 2});
        p.addVertex(kVpFullscreen, {"fullscreen", vpFullscreen, 1});
        p.addVertex(kVpSphere, {"sphere", vpSphere, 0});
        p.addFragment(kFpGbuffer, {"gbuffer", fpGbuffer, 2, false});
        p.addFragment(kFpSun, {"sun", fpSun, 1, false});
        p.addFragment(kFpSunPcf, {"sun-pcf12", fpSunPcf, 1, false});
        p.addFragment(kFpLight, {"point light", fpLight, 0, false});
        return p;
    }();
    return r;
}

// ---- the harness ------------------------------------------------------------------------------

struct Harness {
    explicit Harness(uint32_t threads)
        : rsx([threads] {
              RsxConfig c;
              c.programs = &registry();
              c.rasterThreads = threads;
              c.localMemoryBytes = size_t{256} << 20;
              c.watchdog = std::chrono::milliseconds(60000);
              return c;
          }()),
          fifo(static_cast<uint32_t*>(std::aligned_alloc(4096, kFifoBytes)), &std::free) {
        std::memset(fifo.get(), 0, kFifoBytes);
        if (!rsx.memory().mapMainMemory(0, fifo.get(), kFifoBytes).ok()) std::abort();
    }
    static constexpr size_t kFifoBytes = size_t{4} << 20;

    cmdbuf::CommandWriter writer() { return cmdbuf::CommandWriter(std::span<uint32_t>(fifo.get(), kFifoBytes / 4), 0); }

    // Runs words [0, size) once; returns host ms.
    double run(size_t words) {
        const auto t0 = std::chrono::steady_clock::now();
        rsx.setGetPut(0, static_cast<uint32_t>(words * 4));
        if (rsx.waitIdle(std::chrono::milliseconds(120000)) != WaitResult::kIdle) {
            std::fprintf(stderr, "raster bench: %s\n", rsx.fault() ? rsx.fault()->message.c_str() : "timeout");
            std::abort();
        }
        return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    }

    uint32_t upload(const void* data, size_t bytes) {
        const uint32_t at = m_geometry;
        if (!rsx.memory().writeLocal(at, std::span(static_cast<const std::byte*>(data), bytes))) std::abort();
        m_geometry += static_cast<uint32_t>((bytes + 255) & ~size_t{255});
        return at;
    }

    Rsx rsx;
    std::unique_ptr<uint32_t, decltype(&std::free)> fifo;
    uint32_t m_geometry = kGeometry;
    uint32_t m_programSlot = 0;
};

void check(bool ok) {
    if (!ok) {
        std::fprintf(stderr, "raster bench: command buffer overflow\n");
        std::abort();
    }
}

uint32_t program(Harness& h, uint32_t id, std::span<const float> c) {
    std::vector<uint32_t> d = {id, static_cast<uint32_t>((c.size() + 3) / 4)};
    for (float f : c) d.push_back(std::bit_cast<uint32_t>(f));
    while ((d.size() - 2) % 4) d.push_back(0);
    const uint32_t at = kPrograms + (h.m_programSlot++) * 0x200;
    if (!h.rsx.memory().writeLocal(at, std::as_bytes(std::span(d)))) std::abort();
    return at;
}

// samples: 1, 2 (DIAGONAL_CENTERED_2, stored 2×1) or 4 (SQUARE_CENTERED_4, stored 2×2).
void surface(cmdbuf::CommandWriter& w, uint32_t samples, uint32_t targets, uint32_t width = kW, uint32_t height = kH,
             const uint32_t* offsets = nullptr, uint32_t zeta = 0) {
    const bool msaa = samples > 1;
    const uint32_t sx = msaa ? 2 : 1;
    const uint32_t* rt = offsets ? offsets : (msaa ? kRtMsaa : kRt);
    const uint32_t z = zeta ? zeta : (msaa ? kZetaMsaa : kZeta);
    const uint32_t targetEnum = targets == 4 ? g::SurfaceTarget::TARGET_MRT3 : targets == 0 ? g::SurfaceTarget::NONE : g::SurfaceTarget::TARGET_0;
    const uint32_t pitch = width * sx * 4;
    check(g::setRenderTarget(w, {.antialias = g::antialiasFor(samples), .target = targetEnum, .colorOffset = {rt[0], rt[1], rt[2], rt[3]},
                                 .colorPitch = {pitch, pitch, pitch, pitch}, .zetaOffset = z, .zetaPitch = pitch,
                                 .width = width, .height = height}) &&
          w.put(a::NV4097_SET_COLOR_MASK{.b = true, .g = true, .r = true, .a = true}) &&
          w.put(a::NV4097_SET_COLOR_MASK_MRT{.mrt1_a = true, .mrt1_r = true, .mrt1_g = true, .mrt1_b = true, .mrt2_a = true,
                                             .mrt2_r = true, .mrt2_g = true, .mrt2_b = true, .mrt3_a = true, .mrt3_r = true,
                                             .mrt3_g = true, .mrt3_b = true}));
}

void clearAll(cmdbuf::CommandWriter& w) {
    check(w.put(a::NV4097_SET_COLOR_CLEAR_VALUE{}) && w.put(a::NV4097_SET_ZSTENCIL_CLEAR_VALUE{.stencil = 0, .depth = 0xFFFFFF}) &&
          w.put(a::NV4097_SET_STENCIL_MASK{.mask = 0xFF}) &&
          w.put(a::NV4097_CLEAR_SURFACE{.z = true, .s = true, .r = true, .g = true, .b = true, .a = true}));
}

struct Mesh {
    uint32_t vertexOffset, indexOffset, indexCount;
};

// One grid layer of the scene (raster_scene.h).
Mesh gridLayer(Harness& h, int layer, uint64_t& triangles) {
    const scene::Geometry g = scene::gridLayer(layer);
    triangles += g.indices.size() / 3;
    Mesh m;
    m.vertexOffset = h.upload(g.vertices.data(), g.vertices.size() * 4);
    m.indexOffset = h.upload(g.indices.data(), g.indices.size() * 4);
    m.indexCount = static_cast<uint32_t>(g.indices.size());
    return m;
}

void drawIndexed(cmdbuf::CommandWriter& w, const Mesh& m, uint32_t attributes, uint32_t stride) {
    for (uint32_t i = 0; i < 16; ++i) check(w.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{}, i));
    const uint32_t sizes[3] = {3, 3, 2};
    uint32_t off = 0;
    for (uint32_t i = 0; i < attributes; ++i) {
        check(w.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = g::VertexType::F, .size = sizes[i], .stride = stride}, i) &&
              w.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = m.vertexOffset + off}, i));
        off += sizes[i] * 4;
    }
    check(w.put(a::NV4097_SET_INDEX_ARRAY_ADDRESS{.offset = m.indexOffset}) &&
          w.put(a::NV4097_SET_INDEX_ARRAY_DMA{.location = g::Location::LOCAL, .type = g::IndexType::U32}) &&
          g::drawIndexed(w, g::Primitive::TRIANGLES, 0, m.indexCount));
}

struct Scene {
    std::vector<Mesh> layers;
    uint64_t triangles = 0;
};

void gridState(Harness& h, cmdbuf::CommandWriter& w, bool depthOnly) {
    const glm::mat4 mvp = scene::projection();  // camera at the origin looking down -z
    float c[28] = {};
    for (int r = 0; r < 4; ++r)
        for (int k = 0; k < 4; ++k) c[r * 4 + k] = mvp[k][r];
    c[16] = c[21] = c[26] = 1;  // view rotation = identity
    check(g::setTransformConstants(w, 0, std::span<const float>(c, 28)));
    check(w.put(a::NV4097_SET_TRANSFORM_PROGRAM_START{.slot = kVpGrid}) &&
          w.put(a::NV4097_SET_CULL_FACE_ENABLE{.enable = true}) && w.put(a::NV4097_SET_CULL_FACE{.face = g::CullFace::BACK}) &&
          w.put(a::NV4097_SET_FRONT_FACE{.face = g::FrontFace::CCW}) && w.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = true}) &&
          w.put(a::NV4097_SET_DEPTH_FUNC{.func = g::CompareFunc::LESS}) && w.put(a::NV4097_SET_DEPTH_MASK{.enable = true}) &&
          w.put(a::NV4097_SET_STENCIL_TEST_ENABLE{.enable = false}) && w.put(a::NV4097_SET_BLEND_ENABLE{.enable = false}));
    if (depthOnly) {
        check(w.put(a::NV4097_SET_SHADER_PROGRAM{.location = g::LocationPlus1::LOCAL, .offset = program(h, 0, {})}));
    } else {
        check(w.put(a::NV4097_SET_SHADER_PROGRAM{.location = g::LocationPlus1::LOCAL,
                                                 .offset = program(h, kFpGbuffer, scene::kGbufferConstants)}));
    }
}

size_t gbufferStream(Harness& h, cmdbuf::CommandWriter& w, const Scene& s, uint32_t samples, bool frontToBack, bool depthOnly) {
    surface(w, samples, depthOnly ? 0 : 4);
    clearAll(w);
    gridState(h, w, depthOnly);
    const size_t n = s.layers.size();
    for (size_t k = 0; k < n; ++k) drawIndexed(w, s.layers[frontToBack ? k : n - 1 - k], 3, 32);
    return w.size();
}

void textureUnit(cmdbuf::CommandWriter& w, uint32_t unit, uint32_t offset, uint32_t width, uint32_t height, uint32_t format,
                 uint32_t zfunc = g::TextureZfunc::NEVER, bool linearFilter = false) {
    check(g::bindTexture2D(w, unit, {.offset = offset, .format = format, .width = width, .height = height, .zfunc = zfunc,
                                     .minFilter = linearFilter ? g::TextureMinFilter::LINEAR : g::TextureMinFilter::NEAREST,
                                     .magFilter = linearFilter ? g::TextureMagFilter::LINEAR : g::TextureMagFilter::NEAREST}));
}

Mesh fullscreenTriangle(Harness& h) {
    const float v[6] = {-1, -1, 3, -1, -1, 3};
    const uint32_t idx[3] = {0, 1, 2};
    Mesh m;
    m.vertexOffset = h.upload(v, sizeof v);
    m.indexOffset = h.upload(idx, sizeof idx);
    m.indexCount = 3;
    return m;
}

size_t sunStream(Harness& h, cmdbuf::CommandWriter& w, bool pcf) {
    surface(w, 1, 1, kW, kH, std::array<uint32_t, 4>{kSunOut, kSunOut, kSunOut, kSunOut}.data());
    for (uint32_t u = 1; u <= 3; ++u) textureUnit(w, u, kRt[u], kW, kH, g::TextureFormat::A8R8G8B8);
    textureUnit(w, 4, kZeta, kW, kH, g::TextureFormat::DEPTH24_D8);
    if (pcf) textureUnit(w, 5, kShadowMap, 2048, 2048, g::TextureFormat::DEPTH24_D8, g::TextureZfunc::LEQUAL, true);
    const uint32_t prog = program(h, pcf ? kFpSunPcf : kFpSun, scene::sunConstants());
    const Mesh tri = fullscreenTriangle(h);
    check(w.put(a::NV4097_SET_SHADER_PROGRAM{.location = g::LocationPlus1::LOCAL, .offset = prog}) &&
          w.put(a::NV4097_SET_TRANSFORM_PROGRAM_START{.slot = kVpFullscreen}) &&
          w.put(a::NV4097_SET_CULL_FACE_ENABLE{.enable = false}) && w.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = false}) &&
          w.put(a::NV4097_SET_STENCIL_TEST_ENABLE{.enable = false}) &&
          g::setBlend(w, {.enable = true, .srcRgb = g::BlendFactor::ONE, .srcAlpha = g::BlendFactor::ONE, .dstRgb = g::BlendFactor::ONE,
                          .dstAlpha = g::BlendFactor::ONE}));
    check(w.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{}, 1) && w.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{}, 2) &&
          w.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = g::VertexType::F, .size = 2, .stride = 8}, 0) &&
          w.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = tri.vertexOffset}, 0) &&
          g::drawArrays(w, g::Primitive::TRIANGLES, 0, 3));
    return w.size();
}

Mesh sphere(Harness& h) {
    const scene::Geometry g = scene::sphere();
    Mesh m;
    m.vertexOffset = h.upload(g.vertices.data(), g.vertices.size() * 4);
    m.indexOffset = h.upload(g.indices.data(), g.indices.size() * 4);
    m.indexCount = static_cast<uint32_t>(g.indices.size());
    return m;
}

size_t lightsStream(Harness& h, cmdbuf::CommandWriter& w) {
    surface(w, 1, 1, kW, kH, std::array<uint32_t, 4>{kSunOut, kSunOut, kSunOut, kSunOut}.data());
    textureUnit(w, 1, kRt[1], kW, kH, g::TextureFormat::A8R8G8B8);
    textureUnit(w, 3, kRt[3], kW, kH, g::TextureFormat::A8R8G8B8);
    const Mesh s = sphere(h);
    const uint32_t nullProgram = program(h, 0, {});
    check(w.put(a::NV4097_SET_TRANSFORM_PROGRAM_START{.slot = kVpSphere}) && w.put(a::NV4097_SET_CULL_FACE_ENABLE{.enable = true}) &&
          w.put(a::NV4097_SET_FRONT_FACE{.face = g::FrontFace::CCW}) && w.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = true}) &&
          w.put(a::NV4097_SET_DEPTH_MASK{.enable = false}) && w.put(a::NV4097_SET_STENCIL_TEST_ENABLE{.enable = true}) &&
          w.put(a::NV4097_SET_STENCIL_MASK{.mask = 0xFF}) && w.put(a::NV4097_SET_STENCIL_FUNC_MASK{.mask = 0xFF}) &&
          w.put(a::NV4097_SET_BLEND_FUNC_SFACTOR{.rgb = g::BlendFactor::ONE, .alpha = g::BlendFactor::ONE}) &&
          w.put(a::NV4097_SET_BLEND_FUNC_DFACTOR{.rgb = g::BlendFactor::ONE, .alpha = g::BlendFactor::ONE}));
    for (const scene::Light& light : scene::lights()) {
        float c[16];
        for (int rr = 0; rr < 4; ++rr)
            for (int k = 0; k < 4; ++k) c[rr * 4 + k] = light.mvp[k][rr];
        check(g::setTransformConstants(w, 0, std::span<const float>(c, 16)));
        const uint32_t prog = program(h, kFpLight, light.constants);
        // Mark: back faces behind the geometry (GEQUAL) set stencil to 1.
        check(w.put(a::NV4097_SET_SHADER_PROGRAM{.location = g::LocationPlus1::LOCAL, .offset = nullProgram}) &&
              w.put(a::NV4097_SET_CULL_FACE{.face = g::CullFace::FRONT}) && w.put(a::NV4097_SET_DEPTH_FUNC{.func = g::CompareFunc::GEQUAL}) &&
              w.put(a::NV4097_SET_STENCIL_FUNC{.func = g::CompareFunc::ALWAYS}) && w.put(a::NV4097_SET_STENCIL_FUNC_REF{.ref = 1}) &&
              w.put(a::NV4097_SET_STENCIL_OP_ZPASS{.op = g::StencilOp::REPLACE}) && w.put(a::NV4097_SET_BLEND_ENABLE{.enable = false}));
        drawIndexed(w, s, 1, 12);
        // Shade: front faces (LEQUAL) where marked; the stencil is reset as it is shaded.
        check(w.put(a::NV4097_SET_SHADER_PROGRAM{.location = g::LocationPlus1::LOCAL, .offset = prog}) &&
              w.put(a::NV4097_SET_CULL_FACE{.face = g::CullFace::BACK}) && w.put(a::NV4097_SET_DEPTH_FUNC{.func = g::CompareFunc::LEQUAL}) &&
              w.put(a::NV4097_SET_STENCIL_FUNC{.func = g::CompareFunc::EQUAL}) &&
              w.put(a::NV4097_SET_STENCIL_OP_ZPASS{.op = g::StencilOp::ZERO}) && w.put(a::NV4097_SET_BLEND_ENABLE{.enable = true}));
        drawIndexed(w, s, 1, 12);
    }
    return w.size();
}

size_t resolveStream(cmdbuf::CommandWriter& w) {
    for (uint32_t t = 0; t < 4; ++t) {
        check(w.put(a::NV3089_SET_CONTEXT_DMA_IMAGE{.handle = g::ContextDma::MEMORY_FRAME_BUFFER}) &&
              w.put(a::NV3089_SET_CONTEXT_SURFACE{.handle = g::ContextSurface::SURFACE2D}) &&
              w.put(a::NV3062_SET_CONTEXT_DMA_IMAGE_DESTIN{.handle = g::ContextDma::MEMORY_FRAME_BUFFER}) &&
              w.put(a::NV3062_SET_COLOR_FORMAT{.format = g::Surface2dFormat::A8R8G8B8}) &&
              w.put(a::NV3062_SET_PITCH{.source = kW * 4, .destin = kW * 4}) &&
              w.put(a::NV3062_SET_OFFSET_DESTIN{.offset = kResolve[t]}) &&
              w.put(a::NV3089_SET_COLOR_CONVERSION{.conversion = g::TransferConversion::TRUNCATE}) &&
              w.put(a::NV3089_SET_COLOR_FORMAT{.format = g::TransferScaleFormat::A8R8G8B8}) &&
              w.put(a::NV3089_SET_OPERATION{.operation = g::TransferOperation::SRCCOPY}) &&
              w.put(a::NV3089_CLIP_POINT{.x = 0, .y = 0}) && w.put(a::NV3089_CLIP_SIZE{.width = kW, .height = kH}) &&
              w.put(a::NV3089_IMAGE_OUT_POINT{.x = 0, .y = 0}) && w.put(a::NV3089_IMAGE_OUT_SIZE{.width = kW, .height = kH}) &&
              w.put(a::NV3089_DS_DX{.ratio = 2u << 20}) && w.put(a::NV3089_DT_DY{.ratio = 2u << 20}) &&
              w.put(a::NV3089_IMAGE_IN_SIZE{.width = 2 * kW, .height = 2 * kH}) &&
              w.put(a::NV3089_IMAGE_IN_FORMAT{.pitch = 2 * kW * 4, .origin = g::TransferOrigin::CORNER,
                                              .interpolator = g::TransferInterpolator::FOH}) &&
              w.put(a::NV3089_IMAGE_IN_OFFSET{.offset = kRtMsaa[t]}) && w.put(a::NV3089_IMAGE_IN{.x = 0, .y = 0}));
    }
    return w.size();
}

// The llvmpipe workloads, then cases without an llvmpipe figure (llvmpipeMs 0): the product's
// G-buffer pass at 2× MSAA (DIAGONAL_CENTERED_2), which the next renderer pass needs in ≤ 40 ms.
constexpr RasterCase kExtraCases[] = {
    {"gbuffer-240k-msaa2", 0.0, "gbuffer-240k at 2x MSAA (the product's G-buffer pass; no llvmpipe figure)"},
};
std::vector<RasterCase> allCases() {
    std::vector<RasterCase> all(std::begin(kRasterCases), std::end(kRasterCases));
    all.insert(all.end(), std::begin(kExtraCases), std::end(kExtraCases));
    return all;
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : (v[v.size() / 2 - 1] + v[v.size() / 2]) / 2;
}

}  // namespace

std::vector<RasterResult> runRasterBench(const RasterBenchOptions& o) {
    std::vector<RasterResult> results;
    for (uint32_t threads : o.threads) {
        Harness h(threads);
        Scene s4, s17;
        for (int i = 0; i < 17; ++i) {
            Mesh m = gridLayer(h, i, s17.triangles);
            if (i < 4) {
                s4.layers.push_back(m);
                s4.triangles += m.indexCount / 3;
            }
            s17.layers.push_back(m);
        }
        // A shadow map with content: the depth of a tilted plane.
        {
            std::vector<uint32_t> sm(size_t{2048} * 2048);
            for (uint32_t y = 0; y < 2048; ++y)
                for (uint32_t x = 0; x < 2048; ++x) sm[size_t{y} * 2048 + x] = static_cast<uint32_t>(scene::shadowDepth(x) * 0xFFFFFF) << 8;
            if (!h.rsx.memory().writeLocal(kShadowMap, std::as_bytes(std::span(sm)))) std::abort();
        }
        for (const RasterCase& c : allCases()) {
            if (!o.only.empty() && o.only != c.name) continue;
            const std::string name = c.name;
            auto w = h.writer();
            // Setup not timed: the G-buffers the post passes read.
            if (name == "resolve-msaa4") {
                const size_t n = gbufferStream(h, w, s4, 4, false, false);
                h.run(n);
                w = h.writer();
            } else if (name == "sun" || name == "sun-pcf12" || name == "lights-100") {
                const size_t n = gbufferStream(h, w, s4, 1, false, false);
                h.run(n);
                w = h.writer();
            }
            size_t words = 0;
            uint64_t triangles = s4.triangles;
            if (name == "gbuffer-240k") words = gbufferStream(h, w, s4, 1, false, false);
            else if (name == "gbuffer-240k-f2b") words = gbufferStream(h, w, s4, 1, true, false);
            else if (name == "depth-240k") words = gbufferStream(h, w, s4, 1, false, true);
            else if (name == "gbuffer-1m") words = gbufferStream(h, w, s17, 1, false, false), triangles = s17.triangles;
            else if (name == "gbuffer-240k-msaa4") words = gbufferStream(h, w, s4, 4, false, false);
            else if (name == "gbuffer-240k-msaa2") words = gbufferStream(h, w, s4, 2, false, false);
            else if (name == "resolve-msaa4") words = resolveStream(w), triangles = 0;
            else if (name == "sun") words = sunStream(h, w, false), triangles = 1;
            else if (name == "sun-pcf12") words = sunStream(h, w, true), triangles = 1;
            else if (name == "lights-100") words = lightsStream(h, w), triangles = 100 * 400;
            h.run(words);  // warm-up, untimed, as on the llvmpipe side
            std::vector<double> ms;
            const RsxCounters before = h.rsx.counters();
            for (uint32_t r = 0; r < std::max(1u, o.repetitions); ++r) ms.push_back(h.run(words));
            const RsxCounters after = h.rsx.counters();
            const double reps = std::max(1u, o.repetitions);
            RasterResult res;
            res.name = name;
            res.threads = threads;
            res.msMedian = median(ms);
            res.msMin = *std::min_element(ms.begin(), ms.end());
            res.llvmpipeMs = c.llvmpipeMs;
            res.triangles = triangles;
            res.fragmentsShaded = static_cast<uint64_t>((after.fragmentsShaded - before.fragmentsShaded) / reps);
            res.samplesTested = static_cast<uint64_t>((after.samplesTested - before.samplesTested) / reps);
            res.samplesPassed = static_cast<uint64_t>((after.samplesPassed - before.samplesPassed) / reps);
            res.estRsxMs = static_cast<double>(after.gpuCycles - before.gpuCycles) / reps / Rsx::kClockHz * 1e3;
            results.push_back(res);
        }
    }
    return results;
}

}  // namespace cf::bench

#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

namespace cf::bench {

cf::Status runRasterBenchCommand(const RasterBenchCommand& cmd, std::ostream& out) {
    if (!cmd.options.only.empty()) {
        bool known = false;
        for (const RasterCase& c : allCases()) known |= cmd.options.only == c.name;
        if (!known) return cf::Error{"unknown case", "--case " + cmd.options.only, "see `cellframe bench raster --help`", cf::ExitCode::kUsage};
    }
    for (uint32_t t : cmd.options.threads)
        if (t == 0 || t > 64) return cf::Error{"invalid option", "--threads", "thread counts are 1..64", cf::ExitCode::kUsage};
    const bool peer = !cmd.peer.empty();
    if (peer && cmd.peer != "llvmpipe")
        return cf::Error{"unknown peer", "--peer " + cmd.peer, "the only peer is llvmpipe", cf::ExitCode::kUsage};
    if (peer && !rasterPeerBuilt()) return runRasterPeerInProcess(0, "").error();
    std::ofstream csv;
    if (!cmd.csvPath.empty()) {
        csv.open(cmd.csvPath);
        if (!csv) return cf::Error{"cannot write", cmd.csvPath, std::strerror(errno)};
        csv << "name,threads,ms_median,ms_min,llvmpipe_ms,ratio,triangles,fragments_shaded,est_rsx_ms";
        if (peer) csv << ",samples_passed,llvmpipe_samples_passed,llvmpipe_triangles";
        csv << '\n';
    }
    // Per thread count: cellframe's cases, then the peer's at the same count (a child process).
    std::vector<RasterResult> results;
    for (uint32_t threads : cmd.options.threads) {
        RasterBenchOptions one = cmd.options;
        one.threads = {threads};
        std::vector<RasterResult> part = runRasterBench(one);
        if (peer) {
            auto peerResults = runRasterPeerChild(threads, cmd.options.repetitions, cmd.options.only);
            if (!peerResults) return peerResults.error();
            for (RasterResult& r : part)
                for (const RasterPeerResult& q : *peerResults)
                    if (q.name == r.name) {
                        r.peerRan = true;
                        r.peerMsMedian = q.msMedian;
                        r.peerMsMin = q.msMin;
                        r.peerTriangles = q.triangles;
                        r.peerSamplesPassed = q.samplesPassed;
                    }
        }
        results.insert(results.end(), part.begin(), part.end());
    }
    if (!cmd.json) {
        char line[240];
        if (peer)
            std::snprintf(line, sizeof line, "%-20s %7s %10s %10s %12s %7s %10s %12s %12s %10s %10s\n", "case", "threads", "median ms",
                          "min ms", "llvmpipe ms", "ratio", "est RSX ms", "samples", "lp samples", "triangles", "lp tris");
        else
            std::snprintf(line, sizeof line, "%-20s %7s %10s %10s %12s %7s %10s\n", "case", "threads", "median ms", "min ms",
                          "llvmpipe ms", "ratio", "est RSX ms");
        out << line;
    }
    for (const RasterResult& r : results) {
        // With the peer, llvmpipe's figure is the peer's, measured now; never the table's.
        const double llvmpipeMs = peer ? (r.peerRan ? r.peerMsMedian : 0) : r.llvmpipeMs;
        const double ratio = llvmpipeMs > 0 ? r.msMedian / llvmpipeMs : 0;
        if (cmd.json) {
            nlohmann::json j{{"name", r.name}, {"threads", r.threads}, {"ms_median", r.msMedian}, {"ms_min", r.msMin},
                             {"llvmpipe_ms", llvmpipeMs}, {"ratio", ratio}, {"triangles", r.triangles},
                             {"fragments_shaded", r.fragmentsShaded}, {"samples_tested", r.samplesTested},
                             {"est_rsx_ms", r.estRsxMs}};
            if (peer) {
                j["samples_passed"] = r.samplesPassed;
                j["llvmpipe_ms_min"] = r.peerMsMin;
                j["llvmpipe_samples_passed"] = r.peerSamplesPassed;
                j["llvmpipe_triangles"] = r.peerTriangles;
                j["llvmpipe_table_ms"] = r.llvmpipeMs;
            }
            out << j.dump() << '\n';
        } else {
            char line[240];
            if (peer && !r.peerRan)  // a case llvmpipe has no twin of (gbuffer-240k-msaa2: llvmpipe has no 2x)
                std::snprintf(line, sizeof line, "%-20s %7u %10.1f %10.1f %12s %7s %10.2f %12llu %12s %10llu %10s\n", r.name.c_str(),
                              r.threads, r.msMedian, r.msMin, "-", "-", r.estRsxMs, static_cast<unsigned long long>(r.samplesPassed), "-",
                              static_cast<unsigned long long>(r.triangles), "-");
            else if (peer)
                std::snprintf(line, sizeof line, "%-20s %7u %10.1f %10.1f %12.1f %7.2f %10.2f %12llu %12llu %10llu %10llu\n", r.name.c_str(),
                              r.threads, r.msMedian, r.msMin, llvmpipeMs, ratio, r.estRsxMs, static_cast<unsigned long long>(r.samplesPassed),
                              static_cast<unsigned long long>(r.peerSamplesPassed), static_cast<unsigned long long>(r.triangles),
                              static_cast<unsigned long long>(r.peerTriangles));
            else
                std::snprintf(line, sizeof line, "%-20s %7u %10.1f %10.1f %12.1f %7.2f %10.2f\n", r.name.c_str(), r.threads, r.msMedian,
                              r.msMin, r.llvmpipeMs, ratio, r.estRsxMs);
            out << line;
        }
        if (csv) {
            csv << r.name << ',' << r.threads << ',' << r.msMedian << ',' << r.msMin << ',' << llvmpipeMs << ',' << ratio << ','
                << r.triangles << ',' << r.fragmentsShaded << ',' << r.estRsxMs;
            if (peer) csv << ',' << r.samplesPassed << ',' << r.peerSamplesPassed << ',' << r.peerTriangles;
            csv << '\n';
        }
    }
    if (!cmd.json) {
        if (peer)
            out << "llvmpipe ms = the peer's median in this invocation (Mesa's llvmpipe through EGL surfaceless, "
                   "LP_NUM_THREADS = threads); ratio = median / llvmpipe ms; samples = samples that passed every test per "
                   "frame (cellframe's zpass counter, llvmpipe's GL_SAMPLES_PASSED); est RSX ms = the timing model's estimate "
                   "for the real RSX\n";
        else
            out << "ratio = median / llvmpipe's median on the same work (Mesa 22.3.6, 2 threads, this machine); "
                   "est RSX ms = the timing model's estimate for the real RSX\n";
    }
    return {};
}

}  // namespace cf::bench
