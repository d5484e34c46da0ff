// The explicit state snapshot a draw (or clear) carries from the front end to the rasterizer:
// everything the pipeline reads, decoded from the register file when the draw is issued, so the
// front end can go on changing registers while the back end and the tile threads work.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "gpu_emu/memory.h"
#include "gpu_emu/programs.h"
#include "texture.h"

namespace cf::gpu {

struct StencilFace {
    uint32_t func = 0x207;  // ALWAYS
    uint32_t ref = 0, funcMask = 0xFF, writeMask = 0xFF;
    uint32_t opFail = 0x1E00, opZfail = 0x1E00, opZpass = 0x1E00;  // KEEP
};

struct VertexArray {
    uint32_t type = 0, size = 0, stride = 0, frequency = 0;
    Location location = Location::kLocal;
    uint32_t offset = 0;
};

struct DrawRange {
    uint32_t first, count;
};

struct SurfaceState {
    uint32_t colorFormat = 0;     // cmdbuf::gcm::SurfaceColorFormat
    uint32_t depthFormat = 0;     // Z16 / Z24S8
    uint32_t antialias = 0;       // cmdbuf::gcm::SurfaceAntialias
    uint32_t targets = 0;         // bit i: colour target i enabled (from SET_SURFACE_COLOR_TARGET)
    std::array<Location, 4> colorLocation{};
    std::array<uint32_t, 4> colorOffset{}, colorPitch{};
    Location zetaLocation = Location::kLocal;
    uint32_t zetaOffset = 0, zetaPitch = 0;
    uint32_t clipX = 0, clipY = 0, clipW = 0, clipH = 0;

    uint32_t samples() const;        // 1, 2 or 4
    uint32_t samplesX() const { return samples() >= 2 ? 2 : 1; }  // super-sampled layout
    uint32_t samplesY() const { return samples() == 4 ? 2 : 1; }
    uint32_t colorBytes() const;     // bytes per sample of the colour format (0 if unsupported)
};

struct DrawState {
    uint32_t primitive = 0;
    bool indexed = false;
    std::vector<DrawRange> ranges;
    uint32_t indexOffset = 0, indexType = 0;  // IndexType::U32 / U16
    Location indexLocation = Location::kLocal;
    uint32_t baseIndex = 0, baseOffset = 0;
    bool restartEnable = false;
    uint32_t restartIndex = 0;
    std::array<VertexArray, kVertexAttributes> arrays{};

    SurfaceState surface;
    float viewportScale[4] = {}, viewportOffset[4] = {};
    uint32_t scissorX = 0, scissorY = 0, scissorW = 4096, scissorH = 4096;

    bool cullEnable = false;
    uint32_t cullFace = 0x405, frontFace = 0x901;  // BACK, CCW

    bool depthTest = false, depthWrite = true;
    uint32_t depthFunc = 0x201;  // LESS
    bool depthBounds = false;
    float depthBoundsMin = 0, depthBoundsMax = 1;

    bool stencilTest = false, twoSidedStencil = false;
    StencilFace front, back;

    // SET_ZCULL_EN (non-zero: ZCULL rejects) and SET_ZCULL_STATS_ENABLE (the draw's ZCULL
    // figures count towards the ZCULL_STATS reports).
    bool zcullEnable = true, zcullStats = false;

    uint32_t colorMask = 0x01010101;     // SET_COLOR_MASK (target 0)
    uint32_t colorMaskMrt = 0;           // SET_COLOR_MASK_MRT (targets 1..3)
    std::array<bool, 4> blend{};
    uint32_t blendSrcRgb = 1, blendSrcA = 1, blendDstRgb = 0, blendDstA = 0;
    uint32_t blendEqRgb = 0x8006, blendEqA = 0x8006;
    uint32_t blendColor = 0;

    uint32_t vertexProgram = 0;          // TRANSFORM_PROGRAM_START slot
    Location programLocation = Location::kLocal;
    uint32_t programOffset = 0;
    bool hasFragmentProgram = false;     // SET_SHADER_PROGRAM written

    std::array<TextureDesc, 16> textures{};
    std::shared_ptr<const std::vector<float>> constants;  // 468 × 4, shared until changed

    // Clears: CLEAR_SURFACE mask and values.
    uint32_t clearMask = 0, clearColor = 0, clearDepthStencil = 0;

    // Decoded from the raw register file (16384 words by register address / 4).
    static void decode(const uint32_t* regs, DrawState& out);
};

}  // namespace cf::gpu
