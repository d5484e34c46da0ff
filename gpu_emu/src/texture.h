// Texture units: decoding the NV4097_SET_TEXTURE_* registers of one unit and sampling it.
//
// Layouts in simulated memory (host-endian, shared with the surfaces the ROP writes, so a render
// target can be sampled: render to texture):
//   A8R8G8B8               uint32 0xAARRGGBB per texel
//   W16_Z16_Y16_X16_FLOAT  4 × IEEE half, in order R, G, B, A (x, y, z, w)
//   W32_Z32_Y32_X32_FLOAT  4 × float, R, G, B, A
//   X32_FLOAT              1 × float (R; G = B = 0, A = 1 when sampled)
//   DEPTH24_D8             uint32 (depth24 << 8) | stencil8 — the Z24S8 surface layout; sampled
//                          without compare it returns depth in [0, 1] in all four channels
//   DEPTH16                uint16 depth16 — the Z16 surface layout; sampled like DEPTH24_D8
// Only linear (pitch) layout is supported: the `linear` bit of TEXTURE_FORMAT must be set, pitch
// comes from TEXTURE_CONTROL3. Mip level i (0 = base) starts right after level i − 1, with the
// same pitch and height max(1, h >> i).
// Wrap CLAMP is GL_CLAMP: the coordinate is clamped to [0, 1], so a bilinear footprint at the
// edge is half border colour, while a nearest lookup behaves as CLAMP_TO_EDGE.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "gpu_emu/memory.h"

namespace cf::gpu {

struct TextureDesc {
    uint32_t unit = 0;           // which unit the registers were read from (named in errors)
    bool enabled = false;        // TEXTURE_CONTROL0 bit 31
    Location location = Location::kLocal;
    uint32_t offset = 0;
    uint32_t format = 0;         // cmdbuf::gcm::TextureFormat (bits 12:8 of TEXTURE_FORMAT)
    bool linear = false;
    bool cubemap = false;        // TEXTURE_FORMAT bit 2 (rejected by bind: 2D only)
    bool unnormalized = false;   // texel coordinates instead of [0, 1]
    uint32_t dimension = 2;
    uint32_t levels = 1;         // mipmap count
    uint32_t width = 0, height = 0, pitch = 0;
    uint32_t wrapS = 0, wrapT = 0;  // cmdbuf::gcm::TextureWrap
    uint32_t zfunc = 0;             // cmdbuf::gcm::TextureZfunc
    uint32_t minFilter = 0, magFilter = 0;  // cmdbuf::gcm::TextureMinFilter / MagFilter
    float lodBias = 0, minLod = 0, maxLod = 12;
    uint32_t convolution = 0;    // TEXTURE_FILTER bits 14:13 (cmdbuf::gcm::TextureConvolution)
    uint32_t borderColor = 0;    // 0xAARRGGBB

    // Decodes unit `unit` (0..15) from the raw register file (16384 words by register address / 4).
    static TextureDesc fromRegisters(const uint32_t* regs, uint32_t unit);
    // Depth format with NEVER < zfunc < ALWAYS: fetches are shadow compares (hardware PCF).
    bool isShadowCompare() const;
};

// One bound unit for one draw. bind() validates the whole mip chain against memory once, so
// sampling never leaves it. Not thread-safe: each raster thread binds its own copy (cheap).
class TextureSampler {
public:
    // False (with `error` naming unit, format and range) when the texture cannot be sampled:
    // unsupported format or layout, zero size, memory outside the simulated memory. `enabled`
    // is the caller's business: bind() validates the registers whatever it says.
    bool bind(const TextureDesc& desc, const RsxMemory& memory, std::string* error);
    bool bound() const { return m_base != nullptr; }
    const TextureDesc& desc() const { return m_desc; }

    // A 2×2 quad (pixels 0 1 / 2 3, row-major). The LOD comes from the quad's coordinate
    // differences (as the hardware derives it), plus the unit's bias, clamped to [minLod, maxLod].
    // out[i] = {r, g, b, a} of pixel i.
    void sampleQuad(const float u[4], const float v[4], float out[4][4]);
    // Shadow compare on a quad: ref[i] is the pixel's depth in [0, 1]; out[i] is the 2×2
    // bilinear-weighted fraction of texels passing zfunc (hardware PCF).
    // The compare reads the base level; when the LOD selects a nearest filter it compares one
    // texel (0 or 1). zfunc applies as set (NEVER gives 0, ALWAYS 1); a colour format compares
    // its red channel.
    void sampleQuadCompare(const float u[4], const float v[4], const float ref[4], float out[4]);
    // One sample at an explicit LOD, and one compare at the base level. `lod` stands for the
    // derivative LOD: bias and clamps apply as in sampleQuad, so sampleQuad equals sample() of
    // each pixel at the quad's LOD. compare() filters as the mag filter says.
    void sample(float u, float v, float lod, float out[4]);
    float compare(float u, float v, float ref);

    // Texel fetches so far: nearest 1, bilinear 4, trilinear 8 (4 when the LOD lands exactly on
    // a level or past the last one), PCF 4 (1 with a nearest filter).
    uint64_t taps() const { return m_taps; }
    void resetTaps() { m_taps = 0; }

private:
    // What bind() decodes once so the per-pixel paths only index and filter.
    enum class Kind : uint8_t { kArgb8, kHalf4, kFloat4, kFloat1, kDepth24, kDepth16 };
    enum class MipMode : uint8_t { kNone, kNearest, kLinear };
    struct Level {
        const uint8_t* base = nullptr;
        int32_t width = 0, height = 0;
        float fWidth = 0, fHeight = 0;
    };
    // A TextureWrap mode split into a fold of the coordinate and a rule for texels past the edge.
    struct Axis {
        enum Fold : uint8_t { kNoFold, kRepeat, kMirror, kMirrorOnce };
        enum Edge : uint8_t { kWrapAround, kClampIndex, kBorder };
        Fold fold = kNoFold;
        bool clamp01 = false;  // GL_CLAMP: the coordinate is clamped to [0, 1] before filtering
        Edge edge = kClampIndex;
    };
    struct LodPlan {
        uint32_t level0 = 0, level1 = 0;
        float blend = 0;  // weight of level1 (trilinear); 0 samples level0 only
        bool linear = false;
    };
    // IMAGE_RECT sizes are 16-bit: the longest chain (65535 texels) has 16 levels.
    static constexpr uint32_t kMaxLevels = 16;

    friend struct TextureSamplerOps;  // the per-format filter kernels (texture.cpp)

    TextureDesc m_desc;
    const uint8_t* m_base = nullptr;
    uint64_t m_taps = 0;
    std::array<Level, kMaxLevels> m_levels{};
    uint32_t m_levelCount = 0;
    size_t m_pitch = 0;
    Kind m_kind = Kind::kArgb8;
    MipMode m_mip = MipMode::kNone;
    bool m_minLinear = false, m_magLinear = false;
    uint32_t m_convolution = 0;  // QUINCUNX / QUINCUNX_ALT: the resolve filter (sampleQuad, sample)
    void convolve(float u, float v, float out[4]);
    Axis m_s{}, m_t{};
    float m_uScale = 1, m_vScale = 1;          // unnormalized coordinates → [0, 1]
    float m_lodScaleU = 1, m_lodScaleV = 1;    // coordinate difference → base-level texels
    float m_minLod = 0, m_maxLod = 0, m_bias = 0;
    float m_border[4] = {0, 0, 0, 0};          // in the format's channels (depth: 4 × depth)
    uint32_t m_borderDepth = 0;                // the border as a fixed-point depth, for compares
    uint32_t m_depthMax = 0;                   // 2^24 − 1 or 2^16 − 1 for depth formats
};

}  // namespace cf::gpu
