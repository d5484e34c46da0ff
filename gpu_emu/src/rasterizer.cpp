#include "rasterizer.h"

#include <algorithm>
#include <atomic>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>

#include "cmdbuf/method.h"
#include "common/check.h"
#include "half.h"
#include "bin.h"
#include "fragment_ops.h"
#include "raster_internal.h"
#include "rop.h"
#include "setup.h"
#include "texture.h"
#include "zcull.h"

namespace cf::gpu {

namespace g = cmdbuf::gcm;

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

// ---- raster -----------------------------------------------------------------------------------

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
    std::vector<float> fpConstants;                   // the fragment program's constants, as read at draw time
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
        // Main memory is written by SPUs while the RSX runs, so it is read with atomic loads, as
        // the front end reads commands; a copy taken now is what the draw's quads see.
        auto load = [](const uint8_t* p) {
            return std::atomic_ref<const uint32_t>(*reinterpret_cast<const uint32_t*>(p)).load(std::memory_order_relaxed);
        };
        const uint32_t id = load(d), count = load(d + 4);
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
            scratch.fpConstants.resize(size_t{count} * 4);
            for (size_t i = 0; i < scratch.fpConstants.size(); ++i)
                scratch.fpConstants[i] = std::bit_cast<float>(load(c + i * 4));
            fpConstants = scratch.fpConstants.data();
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
        binChunk(chunk, tilesX, tiles);
    };
    if (chunks <= 1) {
        for (uint32_t c = 0; c < chunks; ++c) setupChunk(c, 0);
    } else {
        m_pool.run(static_cast<uint32_t>(chunks), setupChunk);
    }
    size_t totalTris = 0;
    for (size_t c = 0; c < chunks; ++c) {
        stats += scratch.chunks[c].stats;
        totalTris += scratch.chunks[c].tris.size();
    }
    if (totalTris == 0) return true;

    std::vector<uint32_t>& work = scratch.work;
    tilesWithTriangles(scratch.chunks.data(), chunks, tiles, work);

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
    const RasterTileFn tileFn = m_options.avx2 ? &avx2::rasterTile : &sse2::rasterTile;
    m_pool.run(static_cast<uint32_t>(work.size()), [&](uint32_t task, uint32_t worker) {
        const uint32_t tile = work[task];
        std::vector<BinRun>& runs = scratch.runs[worker];
        binRuns(scratch.chunks.data(), chunks, tile, runs);
        tileFn(rc, m_options.generalOnly, runs.data(), runs.size(), tile % tilesX, tile / tilesX, perWorker[worker],
               perWorkerStats[worker]);
    });
    for (uint32_t w = 0; w < workers; ++w) {
        stats += perWorkerStats[w];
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
