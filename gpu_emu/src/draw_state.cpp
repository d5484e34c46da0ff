#include "draw_state.h"

#include "cmdbuf/args.h"
#include "cmdbuf/method.h"

namespace cf::gpu {

using cmdbuf::Method;
namespace g = cmdbuf::gcm;
namespace a = cmdbuf::args;

namespace {
uint32_t reg(const uint32_t* regs, Method m, uint32_t index = 0) { return regs[cmdbuf::methodInfo(m).address(index) >> 2]; }
float regf(const uint32_t* regs, Method m, uint32_t index = 0) { return std::bit_cast<float>(reg(regs, m, index)); }
Location dmaLocation(uint32_t handle) {
    return handle == g::ContextDma::MEMORY_HOST_BUFFER ? Location::kMain : Location::kLocal;
}
}  // namespace

uint32_t SurfaceState::samples() const {
    switch (antialias) {
        case g::SurfaceAntialias::DIAGONAL_CENTERED_2: return 2;
        case g::SurfaceAntialias::SQUARE_CENTERED_4:
        case g::SurfaceAntialias::SQUARE_ROTATED_4: return 4;
        default: return 1;
    }
}

uint32_t SurfaceState::colorBytes() const {
    switch (colorFormat) {
        case g::SurfaceColorFormat::A8R8G8B8:
        case g::SurfaceColorFormat::X8R8G8B8_Z8R8G8B8:
        case g::SurfaceColorFormat::X8R8G8B8_O8R8G8B8:
        case g::SurfaceColorFormat::F_X32: return 4;
        case g::SurfaceColorFormat::F_W16Z16Y16X16: return 8;
        case g::SurfaceColorFormat::F_W32Z32Y32X32: return 16;
        default: return 0;
    }
}

void DrawState::decode(const uint32_t* regs, DrawState& s) {
    const auto fmt = a::NV4097_SET_SURFACE_FORMAT::unpack(reg(regs, Method::NV4097_SET_SURFACE_FORMAT));
    SurfaceState& sf = s.surface;
    sf.colorFormat = fmt.color;
    sf.depthFormat = fmt.depth;
    sf.antialias = fmt.antialias;
    switch (reg(regs, Method::NV4097_SET_SURFACE_COLOR_TARGET)) {
        case g::SurfaceTarget::TARGET_0: sf.targets = 0x1; break;
        case g::SurfaceTarget::TARGET_1: sf.targets = 0x2; break;
        case g::SurfaceTarget::TARGET_MRT1: sf.targets = 0x3; break;
        case g::SurfaceTarget::TARGET_MRT2: sf.targets = 0x7; break;
        case g::SurfaceTarget::TARGET_MRT3: sf.targets = 0xF; break;
        default: sf.targets = 0; break;
    }
    sf.colorOffset = {reg(regs, Method::NV4097_SET_SURFACE_COLOR_AOFFSET), reg(regs, Method::NV4097_SET_SURFACE_COLOR_BOFFSET),
                      reg(regs, Method::NV4097_SET_SURFACE_COLOR_COFFSET), reg(regs, Method::NV4097_SET_SURFACE_COLOR_DOFFSET)};
    sf.colorPitch = {reg(regs, Method::NV4097_SET_SURFACE_PITCH_A), reg(regs, Method::NV4097_SET_SURFACE_PITCH_B),
                     reg(regs, Method::NV4097_SET_SURFACE_PITCH_C), reg(regs, Method::NV4097_SET_SURFACE_PITCH_D)};
    sf.colorLocation = {dmaLocation(reg(regs, Method::NV4097_SET_CONTEXT_DMA_COLOR_A)),
                        dmaLocation(reg(regs, Method::NV4097_SET_CONTEXT_DMA_COLOR_B)),
                        dmaLocation(reg(regs, Method::NV4097_SET_CONTEXT_DMA_COLOR_C)),
                        dmaLocation(reg(regs, Method::NV4097_SET_CONTEXT_DMA_COLOR_D))};
    sf.zetaOffset = reg(regs, Method::NV4097_SET_SURFACE_ZETA_OFFSET);
    sf.zetaPitch = reg(regs, Method::NV4097_SET_SURFACE_PITCH_Z);
    sf.zetaLocation = dmaLocation(reg(regs, Method::NV4097_SET_CONTEXT_DMA_ZETA));
    const auto ch = a::NV4097_SET_SURFACE_CLIP_HORIZONTAL::unpack(reg(regs, Method::NV4097_SET_SURFACE_CLIP_HORIZONTAL));
    const auto cv = a::NV4097_SET_SURFACE_CLIP_VERTICAL::unpack(reg(regs, Method::NV4097_SET_SURFACE_CLIP_VERTICAL));
    sf.clipX = ch.x;
    sf.clipW = ch.width;
    sf.clipY = cv.y;
    sf.clipH = cv.height;

    for (uint32_t i = 0; i < 4; ++i) {
        s.viewportScale[i] = regf(regs, Method::NV4097_SET_VIEWPORT_SCALE, i);
        s.viewportOffset[i] = regf(regs, Method::NV4097_SET_VIEWPORT_OFFSET, i);
    }
    const auto sh = a::NV4097_SET_SCISSOR_HORIZONTAL::unpack(reg(regs, Method::NV4097_SET_SCISSOR_HORIZONTAL));
    const auto sv = a::NV4097_SET_SCISSOR_VERTICAL::unpack(reg(regs, Method::NV4097_SET_SCISSOR_VERTICAL));
    s.scissorX = sh.x;
    s.scissorW = sh.width;
    s.scissorY = sv.y;
    s.scissorH = sv.height;

    s.cullEnable = reg(regs, Method::NV4097_SET_CULL_FACE_ENABLE) & 1;
    s.cullFace = reg(regs, Method::NV4097_SET_CULL_FACE);
    s.frontFace = reg(regs, Method::NV4097_SET_FRONT_FACE);
    s.depthTest = reg(regs, Method::NV4097_SET_DEPTH_TEST_ENABLE) & 1;
    s.depthWrite = reg(regs, Method::NV4097_SET_DEPTH_MASK) & 1;
    s.depthFunc = reg(regs, Method::NV4097_SET_DEPTH_FUNC);
    s.depthBounds = reg(regs, Method::NV4097_SET_DEPTH_BOUNDS_TEST_ENABLE) & 1;
    s.depthBoundsMin = regf(regs, Method::NV4097_SET_DEPTH_BOUNDS_MIN);
    s.depthBoundsMax = regf(regs, Method::NV4097_SET_DEPTH_BOUNDS_MAX);

    s.stencilTest = reg(regs, Method::NV4097_SET_STENCIL_TEST_ENABLE) & 1;
    s.twoSidedStencil = reg(regs, Method::NV4097_SET_TWO_SIDED_STENCIL_TEST_ENABLE) & 1;
    s.front = {reg(regs, Method::NV4097_SET_STENCIL_FUNC), reg(regs, Method::NV4097_SET_STENCIL_FUNC_REF) & 0xFF,
               reg(regs, Method::NV4097_SET_STENCIL_FUNC_MASK) & 0xFF, reg(regs, Method::NV4097_SET_STENCIL_MASK) & 0xFF,
               reg(regs, Method::NV4097_SET_STENCIL_OP_FAIL), reg(regs, Method::NV4097_SET_STENCIL_OP_ZFAIL),
               reg(regs, Method::NV4097_SET_STENCIL_OP_ZPASS)};
    s.back = {reg(regs, Method::NV4097_SET_BACK_STENCIL_FUNC), reg(regs, Method::NV4097_SET_BACK_STENCIL_FUNC_REF) & 0xFF,
              reg(regs, Method::NV4097_SET_BACK_STENCIL_FUNC_MASK) & 0xFF, reg(regs, Method::NV4097_SET_BACK_STENCIL_MASK) & 0xFF,
              reg(regs, Method::NV4097_SET_BACK_STENCIL_OP_FAIL), reg(regs, Method::NV4097_SET_BACK_STENCIL_OP_ZFAIL),
              reg(regs, Method::NV4097_SET_BACK_STENCIL_OP_ZPASS)};

    s.zcullEnable = reg(regs, Method::NV4097_SET_ZCULL_EN) != 0;
    s.zcullStats = reg(regs, Method::NV4097_SET_ZCULL_STATS_ENABLE) & 1;

    s.colorMask = reg(regs, Method::NV4097_SET_COLOR_MASK);
    s.colorMaskMrt = reg(regs, Method::NV4097_SET_COLOR_MASK_MRT);
    const auto mrt = a::NV4097_SET_BLEND_ENABLE_MRT::unpack(reg(regs, Method::NV4097_SET_BLEND_ENABLE_MRT));
    s.blend = {(reg(regs, Method::NV4097_SET_BLEND_ENABLE) & 1) != 0, mrt.mrt1, mrt.mrt2, mrt.mrt3};
    const auto sfac = a::NV4097_SET_BLEND_FUNC_SFACTOR::unpack(reg(regs, Method::NV4097_SET_BLEND_FUNC_SFACTOR));
    const auto dfac = a::NV4097_SET_BLEND_FUNC_DFACTOR::unpack(reg(regs, Method::NV4097_SET_BLEND_FUNC_DFACTOR));
    const auto eq = a::NV4097_SET_BLEND_EQUATION::unpack(reg(regs, Method::NV4097_SET_BLEND_EQUATION));
    s.blendSrcRgb = sfac.rgb;
    s.blendSrcA = sfac.alpha;
    s.blendDstRgb = dfac.rgb;
    s.blendDstA = dfac.alpha;
    s.blendEqRgb = eq.rgb;
    s.blendEqA = eq.alpha;
    s.blendColor = reg(regs, Method::NV4097_SET_BLEND_COLOR);

    s.vertexProgram = reg(regs, Method::NV4097_SET_TRANSFORM_PROGRAM_START);
    const auto prog = a::NV4097_SET_SHADER_PROGRAM::unpack(reg(regs, Method::NV4097_SET_SHADER_PROGRAM));
    s.hasFragmentProgram = prog.location == g::LocationPlus1::LOCAL || prog.location == g::LocationPlus1::MAIN;
    s.programLocation = prog.location == g::LocationPlus1::MAIN ? Location::kMain : Location::kLocal;
    s.programOffset = prog.offset;

    for (uint32_t i = 0; i < kVertexAttributes; ++i) {
        const auto f = a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT::unpack(reg(regs, Method::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT, i));
        const auto o = a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET::unpack(reg(regs, Method::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET, i));
        s.arrays[i] = {f.type, f.size, f.stride, f.frequency,
                       o.location == g::Location::MAIN ? Location::kMain : Location::kLocal, o.offset};
    }
    s.baseOffset = reg(regs, Method::NV4097_SET_VERTEX_DATA_BASE_OFFSET);
    s.baseIndex = reg(regs, Method::NV4097_SET_VERTEX_DATA_BASE_INDEX);
    const auto idx = a::NV4097_SET_INDEX_ARRAY_DMA::unpack(reg(regs, Method::NV4097_SET_INDEX_ARRAY_DMA));
    s.indexOffset = reg(regs, Method::NV4097_SET_INDEX_ARRAY_ADDRESS);
    s.indexType = idx.type;
    s.indexLocation = idx.location == g::Location::MAIN ? Location::kMain : Location::kLocal;
    s.restartEnable = reg(regs, Method::NV4097_SET_RESTART_INDEX_ENABLE) & 1;
    s.restartIndex = reg(regs, Method::NV4097_SET_RESTART_INDEX);

    for (uint32_t u = 0; u < 16; ++u) s.textures[u] = TextureDesc::fromRegisters(regs, u);

    s.clearColor = reg(regs, Method::NV4097_SET_COLOR_CLEAR_VALUE);
    s.clearDepthStencil = reg(regs, Method::NV4097_SET_ZSTENCIL_CLEAR_VALUE);
}

}  // namespace cf::gpu
