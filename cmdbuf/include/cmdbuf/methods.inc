// The RSX command set, declared once.
//
//   CF_METHOD(NAME, offset, count, stride, FIELDS)
//   CF_FIELD(name, hi, lo, Kind, EnumTable)
//
// NAME      the method's verbatim RSX/libgcm name (grep it against RPCS3 and PSL1GHT).
// offset    the method's byte offset as the command header carries it in bits 15:2, *including*
//           the subchannel in bits 15:13: 3D (NV4097) and the channel methods (NV406E) sit on
//           subchannel 0, NV3062 (2D surface) on 3 (0x6000), NV3089 (scaled image) on 6 (0xC000),
//           as libgcm binds them (RPCS3 gcm_enums.h).
// count     how many consecutive registers the method has (its argument count; 16 for the
//           per-texture-unit and per-vertex-attribute registers, 32 for TRANSFORM_CONSTANT…).
// stride    bytes between two of those registers: 4 for plain arrays, 0x20 for texture units.
// FIELDS    the bit fields of one register word, each CF_FIELD(name, hi, lo, Kind, EnumTable):
//   Uint, Hex, Bool        plain integers (Bool is a single bit);
//   Float                  the whole word is an IEEE-754 f32;
//   Enum / EnumBare        a value from enums.inc table EnumTable (EnumBare prints without "name=");
//   Address                a byte offset whose low bits belong to other fields: kept unshifted;
//   CountMinus1            the word stores value − 1 (DRAW_ARRAYS counts);
//   Bytes                  a size or pitch in bytes;
//   Fixed4, Fixed8, Fixed20  unsigned fixed point with 4, 8 or 20 fraction bits (kept raw).
//
// Sources: RPCS3 rpcs3/Emu/RSX/gcm_enums.h and rsx_decode.h, PSL1GHT ppu/include/rsx/*.h and
// ppu/librsx/, envytools docs/hw/fifo/dma-pusher.rst; see ../../shared/PS3-FACTS.md.
// Simulator-only methods, when there are any, live in the reserved range 0xEF00–0xEFFC
// (subchannel 7, unused by libgcm's object bindings); none are defined yet.
//
// No include guard on purpose: each includer defines the two macros and derives one view.
#ifndef CF_METHOD
#error "define CF_METHOD(NAME, offset, count, stride, FIELDS) before including cmdbuf/methods.inc"
#endif
#ifndef CF_FIELD
#error "define CF_FIELD(name, hi, lo, Kind, EnumTable) before including cmdbuf/methods.inc"
#endif

// ---- NV406E: channel methods (the puller) --------------------------------------------------
CF_METHOD(NV406E_SET_REFERENCE,             0x0050, 1, 4, CF_FIELD(value, 31, 0, Hex, None))
CF_METHOD(NV406E_SET_CONTEXT_DMA_SEMAPHORE, 0x0060, 1, 4, CF_FIELD(handle, 31, 0, Enum, ContextDma))
CF_METHOD(NV406E_SEMAPHORE_OFFSET,          0x0064, 1, 4, CF_FIELD(offset, 31, 0, Hex, None))
CF_METHOD(NV406E_SEMAPHORE_ACQUIRE,         0x0068, 1, 4, CF_FIELD(value, 31, 0, Hex, None))
CF_METHOD(NV406E_SEMAPHORE_RELEASE,         0x006C, 1, 4, CF_FIELD(value, 31, 0, Hex, None))

// ---- NV4097: the 3D engine ----------------------------------------------------------------
CF_METHOD(NV4097_SET_OBJECT,                0x0000, 1, 4, CF_FIELD(handle, 31, 0, Hex, None))
CF_METHOD(NV4097_NO_OPERATION,              0x0100, 1, 4, CF_FIELD(value, 31, 0, Hex, None))
CF_METHOD(NV4097_NOTIFY,                    0x0104, 1, 4, CF_FIELD(value, 31, 0, Hex, None))
CF_METHOD(NV4097_WAIT_FOR_IDLE,             0x0110, 1, 4, CF_FIELD(value, 31, 0, Hex, None))
CF_METHOD(NV4097_SET_CONTEXT_DMA_NOTIFIES,  0x0180, 1, 4, CF_FIELD(handle, 31, 0, Enum, ContextDma))
CF_METHOD(NV4097_SET_CONTEXT_DMA_A,         0x0184, 1, 4, CF_FIELD(handle, 31, 0, Enum, ContextDma))
CF_METHOD(NV4097_SET_CONTEXT_DMA_B,         0x0188, 1, 4, CF_FIELD(handle, 31, 0, Enum, ContextDma))
CF_METHOD(NV4097_SET_CONTEXT_DMA_COLOR_B,   0x018C, 1, 4, CF_FIELD(handle, 31, 0, Enum, ContextDma))
CF_METHOD(NV4097_SET_CONTEXT_DMA_STATE,     0x0190, 1, 4, CF_FIELD(handle, 31, 0, Enum, ContextDma))
CF_METHOD(NV4097_SET_CONTEXT_DMA_COLOR_A,   0x0194, 1, 4, CF_FIELD(handle, 31, 0, Enum, ContextDma))
CF_METHOD(NV4097_SET_CONTEXT_DMA_ZETA,      0x0198, 1, 4, CF_FIELD(handle, 31, 0, Enum, ContextDma))
CF_METHOD(NV4097_SET_CONTEXT_DMA_VERTEX_A,  0x019C, 1, 4, CF_FIELD(handle, 31, 0, Enum, ContextDma))
CF_METHOD(NV4097_SET_CONTEXT_DMA_VERTEX_B,  0x01A0, 1, 4, CF_FIELD(handle, 31, 0, Enum, ContextDma))
CF_METHOD(NV4097_SET_CONTEXT_DMA_SEMAPHORE, 0x01A4, 1, 4, CF_FIELD(handle, 31, 0, Enum, ContextDma))
CF_METHOD(NV4097_SET_CONTEXT_DMA_REPORT,    0x01A8, 1, 4, CF_FIELD(handle, 31, 0, Enum, ContextDma))
CF_METHOD(NV4097_SET_CONTEXT_DMA_COLOR_C,   0x01B4, 1, 4, CF_FIELD(handle, 31, 0, Enum, ContextDma))
CF_METHOD(NV4097_SET_CONTEXT_DMA_COLOR_D,   0x01B8, 1, 4, CF_FIELD(handle, 31, 0, Enum, ContextDma))

// Surfaces: up to 4 colour targets sharing one format, plus the zeta (depth/stencil) buffer.
CF_METHOD(NV4097_SET_SURFACE_CLIP_HORIZONTAL, 0x0200, 1, 4,
          CF_FIELD(x, 15, 0, Uint, None) CF_FIELD(width, 31, 16, Uint, None))
CF_METHOD(NV4097_SET_SURFACE_CLIP_VERTICAL, 0x0204, 1, 4,
          CF_FIELD(y, 15, 0, Uint, None) CF_FIELD(height, 31, 16, Uint, None))
CF_METHOD(NV4097_SET_SURFACE_FORMAT, 0x0208, 1, 4,
          CF_FIELD(color, 4, 0, Enum, SurfaceColorFormat)
          CF_FIELD(depth, 7, 5, Enum, SurfaceDepthFormat)
          CF_FIELD(type, 11, 8, Enum, SurfaceType)
          CF_FIELD(antialias, 15, 12, Enum, SurfaceAntialias)
          CF_FIELD(log2width, 23, 16, Uint, None)
          CF_FIELD(log2height, 31, 24, Uint, None))
CF_METHOD(NV4097_SET_SURFACE_PITCH_A,       0x020C, 1, 4, CF_FIELD(pitch, 31, 0, Bytes, None))
CF_METHOD(NV4097_SET_SURFACE_COLOR_AOFFSET, 0x0210, 1, 4, CF_FIELD(offset, 31, 0, Hex, None))
CF_METHOD(NV4097_SET_SURFACE_ZETA_OFFSET,   0x0214, 1, 4, CF_FIELD(offset, 31, 0, Hex, None))
CF_METHOD(NV4097_SET_SURFACE_COLOR_BOFFSET, 0x0218, 1, 4, CF_FIELD(offset, 31, 0, Hex, None))
CF_METHOD(NV4097_SET_SURFACE_PITCH_B,       0x021C, 1, 4, CF_FIELD(pitch, 31, 0, Bytes, None))
CF_METHOD(NV4097_SET_SURFACE_COLOR_TARGET,  0x0220, 1, 4, CF_FIELD(target, 31, 0, Enum, SurfaceTarget))
CF_METHOD(NV4097_SET_SURFACE_PITCH_Z,       0x022C, 1, 4, CF_FIELD(pitch, 31, 0, Bytes, None))
CF_METHOD(NV4097_INVALIDATE_ZCULL,          0x0234, 1, 4, CF_FIELD(value, 31, 0, Hex, None))
CF_METHOD(NV4097_SET_SURFACE_PITCH_C,       0x0280, 1, 4, CF_FIELD(pitch, 31, 0, Bytes, None))
CF_METHOD(NV4097_SET_SURFACE_PITCH_D,       0x0284, 1, 4, CF_FIELD(pitch, 31, 0, Bytes, None))
CF_METHOD(NV4097_SET_SURFACE_COLOR_COFFSET, 0x0288, 1, 4, CF_FIELD(offset, 31, 0, Hex, None))
CF_METHOD(NV4097_SET_SURFACE_COLOR_DOFFSET, 0x028C, 1, 4, CF_FIELD(offset, 31, 0, Hex, None))
CF_METHOD(NV4097_SET_WINDOW_OFFSET, 0x02B8, 1, 4,
          CF_FIELD(x, 15, 0, Uint, None) CF_FIELD(y, 31, 16, Uint, None))

// Alpha test, blending, colour masks.
CF_METHOD(NV4097_SET_DITHER_ENABLE,         0x0300, 1, 4, CF_FIELD(enable, 0, 0, Bool, None))
CF_METHOD(NV4097_SET_ALPHA_TEST_ENABLE,     0x0304, 1, 4, CF_FIELD(enable, 0, 0, Bool, None))
CF_METHOD(NV4097_SET_ALPHA_FUNC,            0x0308, 1, 4, CF_FIELD(func, 31, 0, Enum, CompareFunc))
CF_METHOD(NV4097_SET_ALPHA_REF,             0x030C, 1, 4, CF_FIELD(ref, 31, 0, Uint, None))
CF_METHOD(NV4097_SET_BLEND_ENABLE,          0x0310, 1, 4, CF_FIELD(enable, 0, 0, Bool, None))
CF_METHOD(NV4097_SET_BLEND_FUNC_SFACTOR, 0x0314, 1, 4,
          CF_FIELD(rgb, 15, 0, Enum, BlendFactor) CF_FIELD(alpha, 31, 16, Enum, BlendFactor))
CF_METHOD(NV4097_SET_BLEND_FUNC_DFACTOR, 0x0318, 1, 4,
          CF_FIELD(rgb, 15, 0, Enum, BlendFactor) CF_FIELD(alpha, 31, 16, Enum, BlendFactor))
CF_METHOD(NV4097_SET_BLEND_COLOR,           0x031C, 1, 4, CF_FIELD(color, 31, 0, Hex, None))
CF_METHOD(NV4097_SET_BLEND_EQUATION, 0x0320, 1, 4,
          CF_FIELD(rgb, 15, 0, Enum, BlendEquation) CF_FIELD(alpha, 31, 16, Enum, BlendEquation))
CF_METHOD(NV4097_SET_COLOR_MASK, 0x0324, 1, 4,
          CF_FIELD(b, 0, 0, Bool, None) CF_FIELD(g, 8, 8, Bool, None)
          CF_FIELD(r, 16, 16, Bool, None) CF_FIELD(a, 24, 24, Bool, None))

// Stencil: front face, then back face (two-sided). PSL1GHT's front/back names are flipped.
CF_METHOD(NV4097_SET_STENCIL_TEST_ENABLE,   0x0328, 1, 4, CF_FIELD(enable, 0, 0, Bool, None))
CF_METHOD(NV4097_SET_STENCIL_MASK,          0x032C, 1, 4, CF_FIELD(mask, 7, 0, Hex, None))
CF_METHOD(NV4097_SET_STENCIL_FUNC,          0x0330, 1, 4, CF_FIELD(func, 31, 0, Enum, CompareFunc))
CF_METHOD(NV4097_SET_STENCIL_FUNC_REF,      0x0334, 1, 4, CF_FIELD(ref, 7, 0, Uint, None))
CF_METHOD(NV4097_SET_STENCIL_FUNC_MASK,     0x0338, 1, 4, CF_FIELD(mask, 7, 0, Hex, None))
CF_METHOD(NV4097_SET_STENCIL_OP_FAIL,       0x033C, 1, 4, CF_FIELD(op, 31, 0, Enum, StencilOp))
CF_METHOD(NV4097_SET_STENCIL_OP_ZFAIL,      0x0340, 1, 4, CF_FIELD(op, 31, 0, Enum, StencilOp))
CF_METHOD(NV4097_SET_STENCIL_OP_ZPASS,      0x0344, 1, 4, CF_FIELD(op, 31, 0, Enum, StencilOp))
CF_METHOD(NV4097_SET_TWO_SIDED_STENCIL_TEST_ENABLE, 0x0348, 1, 4, CF_FIELD(enable, 0, 0, Bool, None))
CF_METHOD(NV4097_SET_BACK_STENCIL_MASK,     0x034C, 1, 4, CF_FIELD(mask, 7, 0, Hex, None))
CF_METHOD(NV4097_SET_BACK_STENCIL_FUNC,     0x0350, 1, 4, CF_FIELD(func, 31, 0, Enum, CompareFunc))
CF_METHOD(NV4097_SET_BACK_STENCIL_FUNC_REF, 0x0354, 1, 4, CF_FIELD(ref, 7, 0, Uint, None))
CF_METHOD(NV4097_SET_BACK_STENCIL_FUNC_MASK, 0x0358, 1, 4, CF_FIELD(mask, 7, 0, Hex, None))
CF_METHOD(NV4097_SET_BACK_STENCIL_OP_FAIL,  0x035C, 1, 4, CF_FIELD(op, 31, 0, Enum, StencilOp))
CF_METHOD(NV4097_SET_BACK_STENCIL_OP_ZFAIL, 0x0360, 1, 4, CF_FIELD(op, 31, 0, Enum, StencilOp))
CF_METHOD(NV4097_SET_BACK_STENCIL_OP_ZPASS, 0x0364, 1, 4, CF_FIELD(op, 31, 0, Enum, StencilOp))
CF_METHOD(NV4097_SET_SHADE_MODE,            0x0368, 1, 4, CF_FIELD(mode, 31, 0, Enum, ShadeMode))
CF_METHOD(NV4097_SET_BLEND_ENABLE_MRT, 0x036C, 1, 4,
          CF_FIELD(mrt1, 1, 1, Bool, None) CF_FIELD(mrt2, 2, 2, Bool, None) CF_FIELD(mrt3, 3, 3, Bool, None))
CF_METHOD(NV4097_SET_COLOR_MASK_MRT, 0x0370, 1, 4,
          CF_FIELD(mrt1_a, 4, 4, Bool, None) CF_FIELD(mrt1_r, 5, 5, Bool, None)
          CF_FIELD(mrt1_g, 6, 6, Bool, None) CF_FIELD(mrt1_b, 7, 7, Bool, None)
          CF_FIELD(mrt2_a, 8, 8, Bool, None) CF_FIELD(mrt2_r, 9, 9, Bool, None)
          CF_FIELD(mrt2_g, 10, 10, Bool, None) CF_FIELD(mrt2_b, 11, 11, Bool, None)
          CF_FIELD(mrt3_a, 12, 12, Bool, None) CF_FIELD(mrt3_r, 13, 13, Bool, None)
          CF_FIELD(mrt3_g, 14, 14, Bool, None) CF_FIELD(mrt3_b, 15, 15, Bool, None))
CF_METHOD(NV4097_SET_LOGIC_OP_ENABLE,       0x0374, 1, 4, CF_FIELD(enable, 0, 0, Bool, None))
CF_METHOD(NV4097_SET_BLEND_COLOR2,          0x037C, 1, 4, CF_FIELD(color, 31, 0, Hex, None))

// Depth bounds: [min, max] compared against the depth already stored at the pixel.
CF_METHOD(NV4097_SET_DEPTH_BOUNDS_TEST_ENABLE, 0x0380, 1, 4, CF_FIELD(enable, 0, 0, Bool, None))
CF_METHOD(NV4097_SET_DEPTH_BOUNDS_MIN,      0x0384, 1, 4, CF_FIELD(value, 31, 0, Float, None))
CF_METHOD(NV4097_SET_DEPTH_BOUNDS_MAX,      0x0388, 1, 4, CF_FIELD(value, 31, 0, Float, None))
CF_METHOD(NV4097_SET_CLIP_MIN,              0x0394, 1, 4, CF_FIELD(value, 31, 0, Float, None))
CF_METHOD(NV4097_SET_CLIP_MAX,              0x0398, 1, 4, CF_FIELD(value, 31, 0, Float, None))
CF_METHOD(NV4097_SET_CONTROL0,              0x03B0, 1, 4, CF_FIELD(value, 31, 0, Hex, None))
CF_METHOD(NV4097_SET_LINE_WIDTH,            0x03B8, 1, 4, CF_FIELD(width, 31, 0, Fixed4, None))

// Scissor, fragment program, viewport.
CF_METHOD(NV4097_SET_SCISSOR_HORIZONTAL, 0x08C0, 1, 4,
          CF_FIELD(x, 15, 0, Uint, None) CF_FIELD(width, 31, 16, Uint, None))
CF_METHOD(NV4097_SET_SCISSOR_VERTICAL, 0x08C4, 1, 4,
          CF_FIELD(y, 15, 0, Uint, None) CF_FIELD(height, 31, 16, Uint, None))
// offset | (location + 1): the address of a fragment program descriptor.
CF_METHOD(NV4097_SET_SHADER_PROGRAM, 0x08E4, 1, 4,
          CF_FIELD(location, 1, 0, Enum, LocationPlus1) CF_FIELD(offset, 31, 2, Address, None))
CF_METHOD(NV4097_SET_VIEWPORT_HORIZONTAL, 0x0A00, 1, 4,
          CF_FIELD(x, 15, 0, Uint, None) CF_FIELD(width, 31, 16, Uint, None))
CF_METHOD(NV4097_SET_VIEWPORT_VERTICAL, 0x0A04, 1, 4,
          CF_FIELD(y, 15, 0, Uint, None) CF_FIELD(height, 31, 16, Uint, None))
CF_METHOD(NV4097_SET_VIEWPORT_OFFSET,       0x0A20, 4, 4, CF_FIELD(value, 31, 0, Float, None))
CF_METHOD(NV4097_SET_VIEWPORT_SCALE,        0x0A30, 4, 4, CF_FIELD(value, 31, 0, Float, None))
CF_METHOD(NV4097_SET_POLY_OFFSET_FILL_ENABLE, 0x0A68, 1, 4, CF_FIELD(enable, 0, 0, Bool, None))

// Depth.
CF_METHOD(NV4097_SET_DEPTH_FUNC,            0x0A6C, 1, 4, CF_FIELD(func, 31, 0, Enum, CompareFunc))
CF_METHOD(NV4097_SET_DEPTH_MASK,            0x0A70, 1, 4, CF_FIELD(enable, 0, 0, Bool, None))
CF_METHOD(NV4097_SET_DEPTH_TEST_ENABLE,     0x0A74, 1, 4, CF_FIELD(enable, 0, 0, Bool, None))
CF_METHOD(NV4097_SET_POLYGON_OFFSET_SCALE_FACTOR, 0x0A78, 1, 4, CF_FIELD(value, 31, 0, Float, None))
CF_METHOD(NV4097_SET_POLYGON_OFFSET_BIAS,   0x0A7C, 1, 4, CF_FIELD(value, 31, 0, Float, None))
CF_METHOD(NV4097_SET_TEX_COORD_CONTROL,     0x0B40, 10, 4, CF_FIELD(value, 31, 0, Hex, None))
// Vertex-program microcode upload (cellframe's vertex programs are native; see TRANSFORM_PROGRAM_START).
CF_METHOD(NV4097_SET_TRANSFORM_PROGRAM,     0x0B80, 32, 4, CF_FIELD(word, 31, 0, Hex, None))

// Vertex arrays: 16 attributes.
CF_METHOD(NV4097_SET_VERTEX_DATA_ARRAY_OFFSET, 0x1680, 16, 4,
          CF_FIELD(offset, 30, 0, Address, None) CF_FIELD(location, 31, 31, Enum, Location))
CF_METHOD(NV4097_INVALIDATE_VERTEX_CACHE_FILE, 0x1710, 1, 4, CF_FIELD(value, 31, 0, Hex, None))
CF_METHOD(NV4097_INVALIDATE_VERTEX_FILE,    0x1714, 1, 4, CF_FIELD(value, 31, 0, Hex, None))
CF_METHOD(NV4097_PIPE_NOP,                  0x1718, 1, 4, CF_FIELD(value, 31, 0, Hex, None))
CF_METHOD(NV4097_SET_VERTEX_DATA_BASE_OFFSET, 0x1738, 1, 4, CF_FIELD(offset, 31, 0, Hex, None))
CF_METHOD(NV4097_SET_VERTEX_DATA_BASE_INDEX, 0x173C, 1, 4, CF_FIELD(index, 31, 0, Uint, None))
CF_METHOD(NV4097_SET_VERTEX_DATA_ARRAY_FORMAT, 0x1740, 16, 4,
          CF_FIELD(type, 3, 0, Enum, VertexType) CF_FIELD(size, 7, 4, Uint, None)
          CF_FIELD(stride, 15, 8, Bytes, None) CF_FIELD(frequency, 31, 16, Uint, None))

// Reports (occlusion queries).
CF_METHOD(NV4097_CLEAR_REPORT_VALUE,        0x17C8, 1, 4, CF_FIELD(type, 31, 0, Enum, ReportType))
CF_METHOD(NV4097_SET_ZPASS_PIXEL_COUNT_ENABLE, 0x17CC, 1, 4, CF_FIELD(enable, 0, 0, Bool, None))
CF_METHOD(NV4097_GET_REPORT, 0x1800, 1, 4,
          CF_FIELD(offset, 23, 0, Hex, None) CF_FIELD(type, 31, 24, Enum, ReportType))
CF_METHOD(NV4097_SET_ZCULL_STATS_ENABLE,    0x1804, 1, 4, CF_FIELD(enable, 0, 0, Bool, None))

// Draws.
CF_METHOD(NV4097_SET_BEGIN_END,             0x1808, 1, 4, CF_FIELD(primitive, 31, 0, EnumBare, Primitive))
CF_METHOD(NV4097_ARRAY_ELEMENT16, 0x180C, 1, 4,
          CF_FIELD(index0, 15, 0, Uint, None) CF_FIELD(index1, 31, 16, Uint, None))
CF_METHOD(NV4097_ARRAY_ELEMENT32,           0x1810, 1, 4, CF_FIELD(index, 31, 0, Uint, None))
CF_METHOD(NV4097_DRAW_ARRAYS, 0x1814, 1, 4,
          CF_FIELD(first, 23, 0, Uint, None) CF_FIELD(count, 31, 24, CountMinus1, None))
CF_METHOD(NV4097_INLINE_ARRAY,              0x1818, 1, 4, CF_FIELD(value, 31, 0, Hex, None))
CF_METHOD(NV4097_SET_INDEX_ARRAY_ADDRESS,   0x181C, 1, 4, CF_FIELD(offset, 31, 0, Hex, None))
CF_METHOD(NV4097_SET_INDEX_ARRAY_DMA, 0x1820, 1, 4,
          CF_FIELD(location, 3, 0, Enum, Location) CF_FIELD(type, 7, 4, Enum, IndexType))
CF_METHOD(NV4097_DRAW_INDEX_ARRAY, 0x1824, 1, 4,
          CF_FIELD(first, 23, 0, Uint, None) CF_FIELD(count, 31, 24, CountMinus1, None))
CF_METHOD(NV4097_SET_FRONT_POLYGON_MODE,    0x1828, 1, 4, CF_FIELD(mode, 31, 0, Enum, PolygonMode))
CF_METHOD(NV4097_SET_BACK_POLYGON_MODE,     0x182C, 1, 4, CF_FIELD(mode, 31, 0, Enum, PolygonMode))
CF_METHOD(NV4097_SET_CULL_FACE,             0x1830, 1, 4, CF_FIELD(face, 31, 0, Enum, CullFace))
CF_METHOD(NV4097_SET_FRONT_FACE,            0x1834, 1, 4, CF_FIELD(face, 31, 0, Enum, FrontFace))
CF_METHOD(NV4097_SET_CULL_FACE_ENABLE,      0x183C, 1, 4, CF_FIELD(enable, 0, 0, Bool, None))

// Texture units (16; eight registers each, 0x20 apart, plus CONTROL3 in its own array).
CF_METHOD(NV4097_SET_TEXTURE_CONTROL3, 0x1840, 16, 4,
          CF_FIELD(pitch, 19, 0, Bytes, None) CF_FIELD(depth, 31, 20, Uint, None))
CF_METHOD(NV4097_SET_TEXTURE_OFFSET,        0x1A00, 16, 0x20, CF_FIELD(offset, 31, 0, Hex, None))
CF_METHOD(NV4097_SET_TEXTURE_FORMAT, 0x1A04, 16, 0x20,
          CF_FIELD(location, 1, 0, Enum, LocationPlus1) CF_FIELD(cubemap, 2, 2, Bool, None)
          CF_FIELD(border, 3, 3, Bool, None) CF_FIELD(dimension, 7, 4, Uint, None)
          CF_FIELD(format, 12, 8, Enum, TextureFormat) CF_FIELD(linear, 13, 13, Bool, None)
          CF_FIELD(unnormalized, 14, 14, Bool, None) CF_FIELD(format_bit7, 15, 15, Bool, None)
          CF_FIELD(mipmap, 31, 16, Uint, None))
CF_METHOD(NV4097_SET_TEXTURE_ADDRESS, 0x1A08, 16, 0x20,
          CF_FIELD(wrap_s, 3, 0, Enum, TextureWrap) CF_FIELD(aniso_bias, 7, 4, Uint, None)
          CF_FIELD(wrap_t, 11, 8, Enum, TextureWrap) CF_FIELD(unsigned_remap, 15, 12, Uint, None)
          CF_FIELD(wrap_r, 19, 16, Enum, TextureWrap) CF_FIELD(gamma, 23, 20, Hex, None)
          CF_FIELD(signed_remap, 27, 24, Uint, None) CF_FIELD(zfunc, 31, 28, Enum, TextureZfunc))
CF_METHOD(NV4097_SET_TEXTURE_CONTROL0, 0x1A0C, 16, 0x20,
          CF_FIELD(alpha_kill, 2, 2, Bool, None) CF_FIELD(max_aniso, 6, 4, Uint, None)
          CF_FIELD(max_lod, 18, 7, Fixed8, None) CF_FIELD(min_lod, 30, 19, Fixed8, None)
          CF_FIELD(enable, 31, 31, Bool, None))
CF_METHOD(NV4097_SET_TEXTURE_CONTROL1,      0x1A10, 16, 0x20, CF_FIELD(remap, 31, 0, Hex, None))
CF_METHOD(NV4097_SET_TEXTURE_FILTER, 0x1A14, 16, 0x20,
          CF_FIELD(bias, 12, 0, Hex, None) CF_FIELD(conv, 14, 13, Enum, TextureConvolution)
          CF_FIELD(min, 19, 16, Enum, TextureMinFilter) CF_FIELD(mag, 27, 24, Enum, TextureMagFilter)
          CF_FIELD(a_signed, 28, 28, Bool, None) CF_FIELD(r_signed, 29, 29, Bool, None)
          CF_FIELD(g_signed, 30, 30, Bool, None) CF_FIELD(b_signed, 31, 31, Bool, None))
CF_METHOD(NV4097_SET_TEXTURE_IMAGE_RECT, 0x1A18, 16, 0x20,
          CF_FIELD(height, 15, 0, Uint, None) CF_FIELD(width, 31, 16, Uint, None))
CF_METHOD(NV4097_SET_TEXTURE_BORDER_COLOR,  0x1A1C, 16, 0x20, CF_FIELD(color, 31, 0, Hex, None))

// Fragment-program control, sync labels, AA, clears.
CF_METHOD(NV4097_SET_SHADER_CONTROL, 0x1D60, 1, 4,
          CF_FIELD(depth_export, 3, 1, Hex, None) CF_FIELD(f32_exports, 6, 6, Bool, None)
          CF_FIELD(registers, 31, 24, Uint, None))
CF_METHOD(NV4097_SET_SEMAPHORE_OFFSET,      0x1D6C, 1, 4, CF_FIELD(offset, 31, 0, Hex, None))
CF_METHOD(NV4097_BACK_END_WRITE_SEMAPHORE_RELEASE, 0x1D70, 1, 4, CF_FIELD(value, 31, 0, Hex, None))
CF_METHOD(NV4097_TEXTURE_READ_SEMAPHORE_RELEASE, 0x1D74, 1, 4, CF_FIELD(value, 31, 0, Hex, None))
CF_METHOD(NV4097_SET_ZMIN_MAX_CONTROL,      0x1D78, 1, 4, CF_FIELD(value, 31, 0, Hex, None))
CF_METHOD(NV4097_SET_ANTI_ALIASING_CONTROL, 0x1D7C, 1, 4,
          CF_FIELD(enable, 0, 0, Bool, None) CF_FIELD(alpha_to_coverage, 4, 4, Bool, None)
          CF_FIELD(alpha_to_one, 8, 8, Bool, None) CF_FIELD(sample_mask, 31, 16, Hex, None))
CF_METHOD(NV4097_SET_SURFACE_COMPRESSION,   0x1D80, 1, 4, CF_FIELD(value, 31, 0, Hex, None))
CF_METHOD(NV4097_SET_ZCULL_EN,              0x1D84, 1, 4, CF_FIELD(value, 31, 0, Hex, None))
CF_METHOD(NV4097_SET_SHADER_WINDOW, 0x1D88, 1, 4,
          CF_FIELD(height, 11, 0, Uint, None) CF_FIELD(origin, 12, 12, Enum, WindowOrigin)
          CF_FIELD(pixel_center, 16, 16, Enum, PixelCenter))
CF_METHOD(NV4097_SET_ZSTENCIL_CLEAR_VALUE, 0x1D8C, 1, 4,
          CF_FIELD(stencil, 7, 0, Uint, None) CF_FIELD(depth, 31, 8, Hex, None))
CF_METHOD(NV4097_SET_COLOR_CLEAR_VALUE, 0x1D90, 1, 4,
          CF_FIELD(b, 7, 0, Uint, None) CF_FIELD(g, 15, 8, Uint, None)
          CF_FIELD(r, 23, 16, Uint, None) CF_FIELD(a, 31, 24, Uint, None))
CF_METHOD(NV4097_CLEAR_SURFACE, 0x1D94, 1, 4,
          CF_FIELD(z, 0, 0, Bool, None) CF_FIELD(s, 1, 1, Bool, None)
          CF_FIELD(r, 4, 4, Bool, None) CF_FIELD(g, 5, 5, Bool, None)
          CF_FIELD(b, 6, 6, Bool, None) CF_FIELD(a, 7, 7, Bool, None))
CF_METHOD(NV4097_SET_CLEAR_RECT_HORIZONTAL, 0x1D98, 1, 4,
          CF_FIELD(x, 15, 0, Uint, None) CF_FIELD(width, 31, 16, Uint, None))
CF_METHOD(NV4097_SET_CLEAR_RECT_VERTICAL, 0x1D9C, 1, 4,
          CF_FIELD(y, 15, 0, Uint, None) CF_FIELD(height, 31, 16, Uint, None))
CF_METHOD(NV4097_SET_RESTART_INDEX_ENABLE,  0x1DAC, 1, 4, CF_FIELD(enable, 0, 0, Bool, None))
CF_METHOD(NV4097_SET_RESTART_INDEX,         0x1DB0, 1, 4, CF_FIELD(index, 31, 0, Uint, None))

// Conditional rendering: mode 1 = always, 2 = draw only while the report at `report` is non-zero.
CF_METHOD(NV4097_SET_RENDER_ENABLE, 0x1E98, 1, 4,
          CF_FIELD(mode, 31, 24, EnumBare, RenderEnableMode) CF_FIELD(report, 23, 0, Hex, None))
CF_METHOD(NV4097_SET_TRANSFORM_PROGRAM_LOAD, 0x1E9C, 1, 4, CF_FIELD(slot, 31, 0, Uint, None))
CF_METHOD(NV4097_SET_TRANSFORM_PROGRAM_START, 0x1EA0, 1, 4, CF_FIELD(slot, 31, 0, Uint, None))
CF_METHOD(NV4097_SET_ZCULL_CONTROL0,        0x1EA4, 1, 4, CF_FIELD(value, 31, 0, Hex, None))
CF_METHOD(NV4097_SET_ZCULL_CONTROL1,        0x1EA8, 1, 4, CF_FIELD(value, 31, 0, Hex, None))
CF_METHOD(NV4097_SET_SCULL_CONTROL,         0x1EAC, 1, 4, CF_FIELD(value, 31, 0, Hex, None))
CF_METHOD(NV4097_SET_TRANSFORM_TIMEOUT,     0x1EF8, 1, 4, CF_FIELD(value, 31, 0, Hex, None))
// Transform constants: LOAD sets the first vec4 slot (of 468), then CONSTANT words fill x, y, z, w…
CF_METHOD(NV4097_SET_TRANSFORM_CONSTANT_LOAD, 0x1EFC, 1, 4, CF_FIELD(slot, 31, 0, Uint, None))
CF_METHOD(NV4097_SET_TRANSFORM_CONSTANT,    0x1F00, 32, 4, CF_FIELD(value, 31, 0, Float, None))
CF_METHOD(NV4097_SET_FREQUENCY_DIVIDER_OPERATION, 0x1FC0, 1, 4, CF_FIELD(value, 31, 0, Hex, None))
CF_METHOD(NV4097_INVALIDATE_L2,             0x1FD8, 1, 4, CF_FIELD(value, 31, 0, Hex, None))
CF_METHOD(NV4097_SET_VERTEX_ATTRIB_INPUT_MASK, 0x1FF0, 1, 4, CF_FIELD(mask, 31, 0, Hex, None))
CF_METHOD(NV4097_SET_VERTEX_ATTRIB_OUTPUT_MASK, 0x1FF4, 1, 4, CF_FIELD(mask, 31, 0, Hex, None))

// ---- NV3062: 2D surface (the blit's destination), subchannel 3 ----------------------------
CF_METHOD(NV3062_SET_OBJECT,                0x6000, 1, 4, CF_FIELD(handle, 31, 0, Hex, None))
CF_METHOD(NV3062_SET_CONTEXT_DMA_IMAGE_SOURCE, 0x6184, 1, 4, CF_FIELD(handle, 31, 0, Enum, ContextDma))
CF_METHOD(NV3062_SET_CONTEXT_DMA_IMAGE_DESTIN, 0x6188, 1, 4, CF_FIELD(handle, 31, 0, Enum, ContextDma))
CF_METHOD(NV3062_SET_COLOR_FORMAT,          0x6300, 1, 4, CF_FIELD(format, 31, 0, Enum, Surface2dFormat))
CF_METHOD(NV3062_SET_PITCH, 0x6304, 1, 4,
          CF_FIELD(source, 15, 0, Bytes, None) CF_FIELD(destin, 31, 16, Bytes, None))
CF_METHOD(NV3062_SET_OFFSET_SOURCE,         0x6308, 1, 4, CF_FIELD(offset, 31, 0, Hex, None))
CF_METHOD(NV3062_SET_OFFSET_DESTIN,         0x630C, 1, 4, CF_FIELD(offset, 31, 0, Hex, None))

// ---- NV3089: scaled image (resolves, downsamples), subchannel 6 ---------------------------
CF_METHOD(NV3089_SET_OBJECT,                0xC000, 1, 4, CF_FIELD(handle, 31, 0, Hex, None))
CF_METHOD(NV3089_SET_CONTEXT_DMA_IMAGE,     0xC184, 1, 4, CF_FIELD(handle, 31, 0, Enum, ContextDma))
CF_METHOD(NV3089_SET_CONTEXT_SURFACE,       0xC198, 1, 4, CF_FIELD(handle, 31, 0, Enum, ContextSurface))
CF_METHOD(NV3089_SET_COLOR_CONVERSION,      0xC2FC, 1, 4, CF_FIELD(conversion, 31, 0, Enum, TransferConversion))
CF_METHOD(NV3089_SET_COLOR_FORMAT,          0xC300, 1, 4, CF_FIELD(format, 31, 0, Enum, TransferScaleFormat))
CF_METHOD(NV3089_SET_OPERATION,             0xC304, 1, 4, CF_FIELD(operation, 31, 0, Enum, TransferOperation))
CF_METHOD(NV3089_CLIP_POINT, 0xC308, 1, 4,
          CF_FIELD(x, 15, 0, Uint, None) CF_FIELD(y, 31, 16, Uint, None))
CF_METHOD(NV3089_CLIP_SIZE, 0xC30C, 1, 4,
          CF_FIELD(width, 15, 0, Uint, None) CF_FIELD(height, 31, 16, Uint, None))
CF_METHOD(NV3089_IMAGE_OUT_POINT, 0xC310, 1, 4,
          CF_FIELD(x, 15, 0, Uint, None) CF_FIELD(y, 31, 16, Uint, None))
CF_METHOD(NV3089_IMAGE_OUT_SIZE, 0xC314, 1, 4,
          CF_FIELD(width, 15, 0, Uint, None) CF_FIELD(height, 31, 16, Uint, None))
CF_METHOD(NV3089_DS_DX,                     0xC318, 1, 4, CF_FIELD(ratio, 31, 0, Fixed20, None))
CF_METHOD(NV3089_DT_DY,                     0xC31C, 1, 4, CF_FIELD(ratio, 31, 0, Fixed20, None))
CF_METHOD(NV3089_IMAGE_IN_SIZE, 0xC400, 1, 4,
          CF_FIELD(width, 15, 0, Uint, None) CF_FIELD(height, 31, 16, Uint, None))
CF_METHOD(NV3089_IMAGE_IN_FORMAT, 0xC404, 1, 4,
          CF_FIELD(pitch, 15, 0, Bytes, None) CF_FIELD(origin, 23, 16, Enum, TransferOrigin)
          CF_FIELD(interpolator, 31, 24, Enum, TransferInterpolator))
CF_METHOD(NV3089_IMAGE_IN_OFFSET,           0xC408, 1, 4, CF_FIELD(offset, 31, 0, Hex, None))
CF_METHOD(NV3089_IMAGE_IN, 0xC40C, 1, 4,
          CF_FIELD(x, 15, 0, Fixed4, None) CF_FIELD(y, 31, 16, Fixed4, None))
