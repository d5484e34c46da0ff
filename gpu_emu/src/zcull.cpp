#include "zcull.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <emmintrin.h>  // SSE2: the x86-64 baseline

#include "cmdbuf/method.h"
#include "fragment_ops.h"

namespace cf::gpu::zcull {

namespace g = cmdbuf::gcm;
using raster::compareFunc;
using raster::kDepthMax;
using raster::stencilAfter;

namespace {

inline bool bit(const uint64_t (&set)[4], uint32_t v) { return (set[v >> 6] >> (v & 63)) & 1u; }
inline void setBit(uint64_t (&set)[4], uint32_t v) { set[v >> 6] |= uint64_t{1} << (v & 63); }

bool fails(const StencilFace& f, uint32_t v) { return !compareFunc(f.func, f.ref & f.funcMask, v & f.funcMask); }

// Scans one block's samples: exact z min / max and whether the stencil is uniform. Four samples
// per SSE2 vector (a block row is 8, 16 or 32 samples); depths are 24-bit, so signed compares
// order them.
void scan(const Surface& sf, const uint8_t* zeta, uint32_t gx, uint32_t gy, Block& b) {
    const uint32_t cols = kBlockSize * sf.samplesX, rows = kBlockSize * sf.samplesY;
    const uint8_t* base = zeta + static_cast<size_t>(gy) * rows * sf.pitch + static_cast<size_t>(gx) * cols * 4;
    uint32_t first;
    std::memcpy(&first, base, 4);
    const __m128i s0 = _mm_set1_epi32(static_cast<int32_t>(first & 0xFF)), low = _mm_set1_epi32(0xFF);
    __m128i zmin = _mm_set1_epi32(static_cast<int32_t>(first >> 8)), zmax = zmin, diff = _mm_setzero_si128();
    for (uint32_t r = 0; r < rows; ++r) {
        const uint8_t* row = base + static_cast<size_t>(r) * sf.pitch;
        for (uint32_t c = 0; c < cols; c += 4) {
            const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(row + c * 4));
            const __m128i z = _mm_srli_epi32(v, 8);
            const __m128i lt = _mm_cmplt_epi32(z, zmin), gt = _mm_cmpgt_epi32(z, zmax);
            zmin = _mm_or_si128(_mm_and_si128(lt, z), _mm_andnot_si128(lt, zmin));
            zmax = _mm_or_si128(_mm_and_si128(gt, z), _mm_andnot_si128(gt, zmax));
            diff = _mm_or_si128(diff, _mm_xor_si128(_mm_and_si128(v, low), s0));
        }
    }
    alignas(16) uint32_t lo[4], hi[4], d[4];
    _mm_store_si128(reinterpret_cast<__m128i*>(lo), zmin);
    _mm_store_si128(reinterpret_cast<__m128i*>(hi), zmax);
    _mm_store_si128(reinterpret_cast<__m128i*>(d), diff);
    b.zmin = std::min(std::min(lo[0], lo[1]), std::min(lo[2], lo[3]));
    b.zmax = std::max(std::max(hi[0], hi[1]), std::max(hi[2], hi[3]));
    b.stencil = static_cast<uint8_t>(first & 0xFF);
    b.flags = static_cast<uint8_t>(kDepthKnown | ((d[0] | d[1] | d[2] | d[3]) == 0 ? kStencilUniform : 0));
}

}  // namespace

DrawPlan makePlan(const DrawState& s, Surface* surface, bool reject, uint32_t dbMin, uint32_t dbMax) {
    DrawPlan p;
    p.surface = surface;
    if (!surface) return p;
    p.reject = reject;
    // A draw's own depth writes keep the blocks' bounds valid for what it rejects: under LESS or
    // LEQUAL stored depths only fall (z max stays an upper bound; GREATER, GEQUAL likewise), and
    // a sample outside the depth bounds is never written, so a block wholly outside stays so.
    const bool depthWrites = s.depthTest && s.depthWrite && s.depthFunc != g::CompareFunc::NEVER && s.depthFunc != g::CompareFunc::EQUAL;
    p.bounds = s.depthBounds;
    p.dbMin = dbMin;
    p.dbMax = dbMax;
    if (s.depthTest) {
        switch (s.depthFunc) {
            case g::CompareFunc::LESS: p.depth = DepthReject::kLess; break;
            case g::CompareFunc::LEQUAL: p.depth = DepthReject::kLequal; break;
            case g::CompareFunc::GREATER: p.depth = DepthReject::kGreater; break;
            case g::CompareFunc::GEQUAL: p.depth = DepthReject::kGequal; break;
            case g::CompareFunc::EQUAL: p.depth = DepthReject::kEqual; break;
            case g::CompareFunc::NEVER: p.depth = DepthReject::kNever; break;
            default: p.depth = DepthReject::kNone; break;
        }
    }
    p.stencilTest = s.stencilTest;
    bool stencilWrites = false;
    if (s.stencilTest) {
        const StencilFace* faces[2] = {&s.front, &s.back};
        const uint32_t faceCount = s.twoSidedStencil ? 2 : 1;
        for (uint32_t v = 0; v < 256; ++v) {
            bool failsQuietly = true, stable = true, depthQuiet = true;
            for (uint32_t i = 0; i < faceCount; ++i) {
                const StencilFace& f = *faces[i];
                if (fails(f, v)) {
                    const bool keeps = stencilAfter(f, f.opFail, v) == v;
                    stable &= keeps;
                    depthQuiet &= keeps;
                    failsQuietly &= keeps;
                } else {
                    failsQuietly = false;
                    const bool zfailKeeps = stencilAfter(f, f.opZfail, v) == v;
                    stable &= zfailKeeps && stencilAfter(f, f.opZpass, v) == v;
                    depthQuiet &= zfailKeeps;
                }
            }
            if (failsQuietly) setBit(p.stencilReject, v);
            if (stable) setBit(p.stencilStable, v);
            else stencilWrites = true;
            p.depthQuietAll &= depthQuiet;
        }
    }
    p.writesZeta = depthWrites || stencilWrites;
    return p;
}

TileView tileView(const DrawPlan& plan, uint32_t tileX, uint32_t tileY) {
    const Surface& sf = *plan.surface;
    TileView v;
    for (uint32_t by = 0; by < kBlocksPerTileRow; ++by) {
        const uint32_t gy = tileY * kBlocksPerTileRow + by;
        if (gy >= sf.fullY) break;
        for (uint32_t bx = 0; bx < kBlocksPerTileRow; ++bx) {
            const uint32_t gx = tileX * kBlocksPerTileRow + bx;
            if (gx >= sf.fullX) break;
            const Block& b = sf.blocks[size_t{gy} * sf.blocksX + gx];
            if (!(b.flags & kDepthKnown)) continue;
            v.anyKnown = true;
            v.minZmax = std::min(v.minZmax, b.zmax);
            v.maxZmin = std::max(v.maxZmin, b.zmin);
        }
    }
    return v;
}

uint64_t rejectedBlocks(const DrawPlan& plan, const TileView& view, const raster::Triangle& t, int32_t x0, int32_t y0, int32_t x1,
                        int32_t y1, uint32_t tileX, uint32_t tileY, DrawStats& stats) {
    const Surface& sf = *plan.surface;
    const int32_t tx0 = static_cast<int32_t>(tileX * raster::kTileSize), ty0 = static_cast<int32_t>(tileY * raster::kTileSize);
    const int32_t bs = static_cast<int32_t>(kBlockSize);
    uint64_t rejected = 0;
    const double a0 = t.z.a0, ax = t.z.ax, ay = t.z.ay;
    // The depths the covered samples of pixels [px0, px1] × [py0, py1] can have: the depth plane
    // at the corners of the pixels (samples lie inside them), widened by far more than the
    // rasterizer's rounding in double; samples outside [0, 1] are clipped.
    auto depthRange = [&](int32_t px0, int32_t py0, int32_t px1, int32_t py1, uint32_t& dmin, uint32_t& dmax) {
        const double cx[2] = {static_cast<double>(px0), static_cast<double>(px1 + 1)};
        const double cy[2] = {static_cast<double>(py0), static_cast<double>(py1 + 1)};
        double lo = 0, hi = 0;
        for (int c = 0; c < 4; ++c) {
            const double z = a0 + ax * cx[c & 1] + ay * cy[c >> 1];
            lo = c == 0 ? z : std::min(lo, z);
            hi = c == 0 ? z : std::max(hi, z);
        }
        const double margin = 1e-9 * (1.0 + std::fabs(a0) + std::fabs(ax) * cx[1] + std::fabs(ay) * cy[1]);
        lo -= margin;
        hi += margin;
        dmin = lo <= 0.0 ? 0u : lo >= 1.0 ? kDepthMax : raster::depth24(lo);
        dmax = hi >= 1.0 ? kDepthMax : hi <= 0.0 ? 0u : raster::depth24(hi);
    };
    // A triangle over at most 2 × 2 blocks (most of them) uses one range for all its blocks.
    const bool perBlock = (x1 - x0) >= 2 * bs || (y1 - y0) >= 2 * bs;
    uint32_t triMin = 0, triMax = kDepthMax;
    if (!perBlock && plan.depth != DepthReject::kNone) depthRange(x0, y0, x1, y1, triMin, triMax);
    // Depth alone (the G-buffer's case): when the triangle's range fails against no block of the
    // tile, no block is tested one by one (the pairs still count as tested).
    if (!plan.bounds && !plan.stencilTest) {
        bool hopeless = !view.anyKnown || plan.depth == DepthReject::kNone;
        if (!hopeless && !perBlock) {
            switch (plan.depth) {
                case DepthReject::kLess: hopeless = triMin < view.minZmax; break;
                case DepthReject::kLequal: hopeless = triMin <= view.minZmax; break;
                case DepthReject::kGreater: hopeless = triMax > view.maxZmin; break;
                case DepthReject::kGequal: hopeless = triMax >= view.maxZmin; break;
                default: break;
            }
        }
        if (hopeless) {
            const int32_t bx0 = (x0 - tx0) / bs, by0 = (y0 - ty0) / bs;
            const int32_t bx1 = std::min((x1 - tx0) / bs, static_cast<int32_t>(sf.fullX) - 1 - static_cast<int32_t>(tileX * kBlocksPerTileRow));
            const int32_t by1 = std::min((y1 - ty0) / bs, static_cast<int32_t>(sf.fullY) - 1 - static_cast<int32_t>(tileY * kBlocksPerTileRow));
            if (bx1 >= bx0 && by1 >= by0) stats.zcullPairsTested += static_cast<uint64_t>((bx1 - bx0 + 1) * (by1 - by0 + 1));
            return 0;
        }
    }
    for (int32_t by = (y0 - ty0) / bs; by <= (y1 - ty0) / bs; ++by) {
        const uint32_t gy = tileY * kBlocksPerTileRow + static_cast<uint32_t>(by);
        if (gy >= sf.fullY) break;
        const int32_t py0 = std::max(y0, ty0 + by * bs), py1 = std::min(y1, ty0 + by * bs + bs - 1);
        for (int32_t bx = (x0 - tx0) / bs; bx <= (x1 - tx0) / bs; ++bx) {
            const uint32_t gx = tileX * kBlocksPerTileRow + static_cast<uint32_t>(bx);
            if (gx >= sf.fullX) break;
            const Block& b = sf.blocks[size_t{gy} * sf.blocksX + gx];
            ++stats.zcullPairsTested;
            const uint64_t mask = uint64_t{1} << (static_cast<uint32_t>(by) * kBlocksPerTileRow + static_cast<uint32_t>(bx));
            const bool known = b.flags & kDepthKnown, uniform = b.flags & kStencilUniform;
            bool reject = false;
            // Depth bounds: every stored depth of the block is outside the range.
            if (plan.bounds && known)
                reject = b.zmax < plan.dbMin || b.zmin > plan.dbMax;
            // Stencil: the block's one value fails, and keeps failing, for every face.
            if (!reject && plan.stencilTest && uniform) reject = bit(plan.stencilReject, b.stencil);
            // Depth: the triangle's depth range over the block against the stored range, when a
            // failure changes no stencil.
            if (!reject && plan.depth != DepthReject::kNone && known &&
                (!plan.stencilTest || plan.depthQuietAll || (uniform && bit(plan.stencilStable, b.stencil)))) {
                if (plan.depth == DepthReject::kNever) {
                    reject = true;
                } else {
                    uint32_t dmin = triMin, dmax = triMax;
                    if (perBlock) depthRange(std::max(x0, tx0 + bx * bs), py0, std::min(x1, tx0 + bx * bs + bs - 1), py1, dmin, dmax);
                    switch (plan.depth) {
                        case DepthReject::kLess: reject = dmin >= b.zmax; break;
                        case DepthReject::kLequal: reject = dmin > b.zmax; break;
                        case DepthReject::kGreater: reject = dmax <= b.zmin; break;
                        case DepthReject::kGequal: reject = dmax < b.zmin; break;
                        case DepthReject::kEqual: reject = dmin > b.zmax || dmax < b.zmin; break;
                        default: break;
                    }
                }
            }
            if (reject) {
                rejected |= mask;
                ++stats.zcullPairsRejected;
            }
        }
    }
    return rejected;
}

void refreshBlocks(const DrawPlan& plan, const uint8_t* zeta, uint32_t tileX, uint32_t tileY, uint64_t dirty) {
    Surface& sf = *plan.surface;
    for (uint64_t d = dirty; d; d &= d - 1) {
        const uint32_t i = static_cast<uint32_t>(__builtin_ctzll(d));
        const uint32_t gx = tileX * kBlocksPerTileRow + i % kBlocksPerTileRow, gy = tileY * kBlocksPerTileRow + i / kBlocksPerTileRow;
        if (gx >= sf.fullX || gy >= sf.fullY) continue;
        scan(sf, zeta, gx, gy, sf.blocks[size_t{gy} * sf.blocksX + gx]);
    }
}

Surface* Zcull::bind(const SurfaceState& st) {
    const uint32_t width = st.clipX + st.clipW, height = st.clipY + st.clipH;
    for (size_t i = 0; i < m_surfaces.size(); ++i) {
        Surface& sf = *m_surfaces[i];
        if (sf.location == st.zetaLocation && sf.offset == st.zetaOffset && sf.pitch == st.zetaPitch &&
            sf.antialias == st.antialias && sf.width == width && sf.height == height) {
            if (i + 1 != m_surfaces.size()) std::rotate(m_surfaces.begin() + static_cast<std::ptrdiff_t>(i), m_surfaces.begin() + static_cast<std::ptrdiff_t>(i) + 1, m_surfaces.end());
            return m_surfaces.back().get();
        }
    }
    auto sf = std::make_unique<Surface>();
    sf->location = st.zetaLocation;
    sf->offset = st.zetaOffset;
    sf->pitch = st.zetaPitch;
    sf->antialias = st.antialias;
    sf->width = width;
    sf->height = height;
    sf->samplesX = st.samplesX();
    sf->samplesY = st.samplesY();
    sf->blocksX = (width + kBlockSize - 1) / kBlockSize;
    sf->blocksY = (height + kBlockSize - 1) / kBlockSize;
    sf->fullX = width / kBlockSize;
    sf->fullY = height / kBlockSize;
    sf->blocks.assign(size_t{sf->blocksX} * sf->blocksY, Block{});
    invalidateRange(sf->location, sf->offset, sf->bytes());  // another layout over the same memory
    constexpr size_t kMaxSurfaces = 64;                       // forgetting one only loses rejections
    if (m_surfaces.size() >= kMaxSurfaces) m_surfaces.erase(m_surfaces.begin());
    m_surfaces.push_back(std::move(sf));
    return m_surfaces.back().get();
}

void Zcull::cleared(const SurfaceState& st, const uint8_t* zeta, int32_t x0, int32_t y0, int32_t x1, int32_t y1, bool depth,
                    uint32_t stencilMask, uint32_t value) {
    Surface& sf = *bind(st);
    const int32_t bs = static_cast<int32_t>(kBlockSize);
    for (int32_t by = y0 / bs; by <= y1 / bs && by < static_cast<int32_t>(sf.fullY); ++by) {
        for (int32_t bx = x0 / bs; bx <= x1 / bs && bx < static_cast<int32_t>(sf.fullX); ++bx) {
            Block& b = sf.blocks[static_cast<size_t>(by) * sf.blocksX + static_cast<size_t>(bx)];
            const bool whole = bx * bs >= x0 && bx * bs + bs - 1 <= x1 && by * bs >= y0 && by * bs + bs - 1 <= y1;
            if (!whole) {  // partly cleared: describe it from memory
                scan(sf, zeta, static_cast<uint32_t>(bx), static_cast<uint32_t>(by), b);
                continue;
            }
            if (depth) {
                b.zmin = b.zmax = value >> 8;
                b.flags |= kDepthKnown;
            }
            if (stencilMask == 0xFF) {
                b.stencil = static_cast<uint8_t>(value & 0xFF);
                b.flags |= kStencilUniform;
            } else if (stencilMask != 0 && (b.flags & kStencilUniform)) {
                b.stencil = static_cast<uint8_t>((b.stencil & ~stencilMask) | (value & stencilMask));
            }
        }
    }
}

void Zcull::invalidateAll() {
    for (auto& sf : m_surfaces) std::fill(sf->blocks.begin(), sf->blocks.end(), Block{});
}

void Zcull::invalidateRange(Location location, uint32_t offset, uint64_t bytes) {
    const uint64_t lo = offset, hi = uint64_t{offset} + bytes;
    std::erase_if(m_surfaces, [&](const std::unique_ptr<Surface>& sf) {
        return sf->location == location && sf->offset < hi && lo < uint64_t{sf->offset} + sf->bytes();
    });
}

}  // namespace cf::gpu::zcull
