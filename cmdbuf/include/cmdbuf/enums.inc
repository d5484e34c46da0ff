// The named values of RSX method fields, declared once.
//
//   CF_ENUM(Table, value, NAME)
//
// NAME is the libgcm constant without its CELL_GCM_ prefix (and without the table's own prefix
// where libgcm has one, e.g. CELL_GCM_SURFACE_A8R8G8B8 -> A8R8G8B8). Sources: PSL1GHT
// ppu/include/rsx/gcm_sys.h, RPCS3 rpcs3/Emu/RSX/gcm_enums.h. No include guard on purpose.
#ifndef CF_ENUM
#error "define CF_ENUM(Table, value, NAME) before including cmdbuf/enums.inc"
#endif

CF_ENUM(ContextDma, 0xFEED0000, MEMORY_FRAME_BUFFER)
CF_ENUM(ContextDma, 0xFEED0001, MEMORY_HOST_BUFFER)
CF_ENUM(ContextDma, 0x66606660, SEMAPHORE_RW)
CF_ENUM(ContextDma, 0x66616661, SEMAPHORE_R)
CF_ENUM(ContextDma, 0x66626660, REPORT_LOCATION_LOCAL)
CF_ENUM(ContextDma, 0xBAD68000, REPORT_LOCATION_MAIN)
CF_ENUM(ContextDma, 0x6660420F, NOTIFY_MAIN_0)

CF_ENUM(Location, 0, LOCAL)
CF_ENUM(Location, 1, MAIN)

// SET_SHADER_PROGRAM and TEXTURE_FORMAT encode location + 1.
CF_ENUM(LocationPlus1, 1, LOCAL)
CF_ENUM(LocationPlus1, 2, MAIN)

CF_ENUM(SurfaceColorFormat, 0x01, X1R5G5B5_Z1R5G5B5)
CF_ENUM(SurfaceColorFormat, 0x02, X1R5G5B5_O1R5G5B5)
CF_ENUM(SurfaceColorFormat, 0x03, R5G6B5)
CF_ENUM(SurfaceColorFormat, 0x04, X8R8G8B8_Z8R8G8B8)
CF_ENUM(SurfaceColorFormat, 0x05, X8R8G8B8_O8R8G8B8)
CF_ENUM(SurfaceColorFormat, 0x08, A8R8G8B8)
CF_ENUM(SurfaceColorFormat, 0x09, B8)
CF_ENUM(SurfaceColorFormat, 0x0A, G8B8)
CF_ENUM(SurfaceColorFormat, 0x0B, F_W16Z16Y16X16)
CF_ENUM(SurfaceColorFormat, 0x0C, F_W32Z32Y32X32)
CF_ENUM(SurfaceColorFormat, 0x0D, F_X32)
CF_ENUM(SurfaceColorFormat, 0x0E, X8B8G8R8_Z8B8G8R8)
CF_ENUM(SurfaceColorFormat, 0x0F, X8B8G8R8_O8B8G8R8)
CF_ENUM(SurfaceColorFormat, 0x10, A8B8G8R8)

CF_ENUM(SurfaceDepthFormat, 1, Z16)
CF_ENUM(SurfaceDepthFormat, 2, Z24S8)

CF_ENUM(SurfaceType, 1, PITCH)
CF_ENUM(SurfaceType, 2, SWIZZLE)

CF_ENUM(SurfaceAntialias, 0, CENTER_1)
CF_ENUM(SurfaceAntialias, 3, DIAGONAL_CENTERED_2)
CF_ENUM(SurfaceAntialias, 4, SQUARE_CENTERED_4)
CF_ENUM(SurfaceAntialias, 5, SQUARE_ROTATED_4)

CF_ENUM(SurfaceTarget, 0x00, NONE)
CF_ENUM(SurfaceTarget, 0x01, TARGET_0)
CF_ENUM(SurfaceTarget, 0x02, TARGET_1)
CF_ENUM(SurfaceTarget, 0x13, TARGET_MRT1)
CF_ENUM(SurfaceTarget, 0x17, TARGET_MRT2)
CF_ENUM(SurfaceTarget, 0x1F, TARGET_MRT3)

CF_ENUM(CompareFunc, 0x200, NEVER)
CF_ENUM(CompareFunc, 0x201, LESS)
CF_ENUM(CompareFunc, 0x202, EQUAL)
CF_ENUM(CompareFunc, 0x203, LEQUAL)
CF_ENUM(CompareFunc, 0x204, GREATER)
CF_ENUM(CompareFunc, 0x205, NOTEQUAL)
CF_ENUM(CompareFunc, 0x206, GEQUAL)
CF_ENUM(CompareFunc, 0x207, ALWAYS)

CF_ENUM(StencilOp, 0x0000, ZERO)
CF_ENUM(StencilOp, 0x1E00, KEEP)
CF_ENUM(StencilOp, 0x1E01, REPLACE)
CF_ENUM(StencilOp, 0x1E02, INCR)
CF_ENUM(StencilOp, 0x1E03, DECR)
CF_ENUM(StencilOp, 0x150A, INVERT)
CF_ENUM(StencilOp, 0x8507, INCR_WRAP)
CF_ENUM(StencilOp, 0x8508, DECR_WRAP)

CF_ENUM(BlendFactor, 0x0000, ZERO)
CF_ENUM(BlendFactor, 0x0001, ONE)
CF_ENUM(BlendFactor, 0x0300, SRC_COLOR)
CF_ENUM(BlendFactor, 0x0301, ONE_MINUS_SRC_COLOR)
CF_ENUM(BlendFactor, 0x0302, SRC_ALPHA)
CF_ENUM(BlendFactor, 0x0303, ONE_MINUS_SRC_ALPHA)
CF_ENUM(BlendFactor, 0x0304, DST_ALPHA)
CF_ENUM(BlendFactor, 0x0305, ONE_MINUS_DST_ALPHA)
CF_ENUM(BlendFactor, 0x0306, DST_COLOR)
CF_ENUM(BlendFactor, 0x0307, ONE_MINUS_DST_COLOR)
CF_ENUM(BlendFactor, 0x0308, SRC_ALPHA_SATURATE)
CF_ENUM(BlendFactor, 0x8001, CONSTANT_COLOR)
CF_ENUM(BlendFactor, 0x8002, ONE_MINUS_CONSTANT_COLOR)
CF_ENUM(BlendFactor, 0x8003, CONSTANT_ALPHA)
CF_ENUM(BlendFactor, 0x8004, ONE_MINUS_CONSTANT_ALPHA)

CF_ENUM(BlendEquation, 0x8006, FUNC_ADD)
CF_ENUM(BlendEquation, 0x8007, MIN)
CF_ENUM(BlendEquation, 0x8008, MAX)
CF_ENUM(BlendEquation, 0x800A, FUNC_SUBTRACT)
CF_ENUM(BlendEquation, 0x800B, FUNC_REVERSE_SUBTRACT)
CF_ENUM(BlendEquation, 0xF005, FUNC_REVERSE_SUBTRACT_SIGNED)
CF_ENUM(BlendEquation, 0xF006, FUNC_ADD_SIGNED)
CF_ENUM(BlendEquation, 0xF007, FUNC_REVERSE_ADD_SIGNED)

CF_ENUM(CullFace, 0x0404, FRONT)
CF_ENUM(CullFace, 0x0405, BACK)
CF_ENUM(CullFace, 0x0408, FRONT_AND_BACK)

CF_ENUM(FrontFace, 0x0900, CW)
CF_ENUM(FrontFace, 0x0901, CCW)

CF_ENUM(PolygonMode, 0x1B00, POINT)
CF_ENUM(PolygonMode, 0x1B01, LINE)
CF_ENUM(PolygonMode, 0x1B02, FILL)

CF_ENUM(ShadeMode, 0x1D00, FLAT)
CF_ENUM(ShadeMode, 0x1D01, SMOOTH)

CF_ENUM(WindowOrigin, 0, TOP)
CF_ENUM(WindowOrigin, 1, BOTTOM)

CF_ENUM(PixelCenter, 0, HALF)
CF_ENUM(PixelCenter, 1, INTEGER)

// SET_BEGIN_END: 0 ends the primitive, 1..10 begin one.
CF_ENUM(Primitive, 0, END)
CF_ENUM(Primitive, 1, POINTS)
CF_ENUM(Primitive, 2, LINES)
CF_ENUM(Primitive, 3, LINE_LOOP)
CF_ENUM(Primitive, 4, LINE_STRIP)
CF_ENUM(Primitive, 5, TRIANGLES)
CF_ENUM(Primitive, 6, TRIANGLE_STRIP)
CF_ENUM(Primitive, 7, TRIANGLE_FAN)
CF_ENUM(Primitive, 8, QUADS)
CF_ENUM(Primitive, 9, QUAD_STRIP)
CF_ENUM(Primitive, 10, POLYGON)

CF_ENUM(VertexType, 1, S1)
CF_ENUM(VertexType, 2, F)
CF_ENUM(VertexType, 3, SF)
CF_ENUM(VertexType, 4, UB)
CF_ENUM(VertexType, 5, S32K)
CF_ENUM(VertexType, 6, CMP)
CF_ENUM(VertexType, 7, UB256)

CF_ENUM(IndexType, 0, U32)
CF_ENUM(IndexType, 1, U16)

CF_ENUM(ReportType, 1, ZPASS_PIXEL_CNT)
CF_ENUM(ReportType, 2, ZCULL_STATS)
CF_ENUM(ReportType, 3, ZCULL_STATS1)
CF_ENUM(ReportType, 4, ZCULL_STATS2)
CF_ENUM(ReportType, 5, ZCULL_STATS3)

// SET_RENDER_ENABLE mode; lower case as cellGcmSetRenderEnable's documentation words them.
CF_ENUM(RenderEnableMode, 1, always)
CF_ENUM(RenderEnableMode, 2, conditional)

// TEXTURE_FORMAT bits 12:8 (the CELL_GCM_TEXTURE_* value without its 0x80 bit and the
// LN (0x20) / UN (0x40) flags, which have fields of their own).
CF_ENUM(TextureFormat, 0x01, B8)
CF_ENUM(TextureFormat, 0x02, A1R5G5B5)
CF_ENUM(TextureFormat, 0x03, A4R4G4B4)
CF_ENUM(TextureFormat, 0x04, R5G6B5)
CF_ENUM(TextureFormat, 0x05, A8R8G8B8)
CF_ENUM(TextureFormat, 0x06, COMPRESSED_DXT1)
CF_ENUM(TextureFormat, 0x07, COMPRESSED_DXT23)
CF_ENUM(TextureFormat, 0x08, COMPRESSED_DXT45)
CF_ENUM(TextureFormat, 0x0B, G8B8)
CF_ENUM(TextureFormat, 0x0F, R6G5B5)
CF_ENUM(TextureFormat, 0x10, DEPTH24_D8)
CF_ENUM(TextureFormat, 0x11, DEPTH24_D8_FLOAT)
CF_ENUM(TextureFormat, 0x12, DEPTH16)
CF_ENUM(TextureFormat, 0x13, DEPTH16_FLOAT)
CF_ENUM(TextureFormat, 0x14, X16)
CF_ENUM(TextureFormat, 0x15, Y16_X16)
CF_ENUM(TextureFormat, 0x17, R5G5B5A1)
CF_ENUM(TextureFormat, 0x1A, W16_Z16_Y16_X16_FLOAT)
CF_ENUM(TextureFormat, 0x1B, W32_Z32_Y32_X32_FLOAT)
CF_ENUM(TextureFormat, 0x1C, X32_FLOAT)
CF_ENUM(TextureFormat, 0x1D, D1R5G5B5)
CF_ENUM(TextureFormat, 0x1E, D8R8G8B8)
CF_ENUM(TextureFormat, 0x1F, Y16_X16_FLOAT)

CF_ENUM(TextureWrap, 1, WRAP)
CF_ENUM(TextureWrap, 2, MIRROR)
CF_ENUM(TextureWrap, 3, CLAMP_TO_EDGE)
CF_ENUM(TextureWrap, 4, BORDER)
CF_ENUM(TextureWrap, 5, CLAMP)
CF_ENUM(TextureWrap, 6, MIRROR_ONCE_CLAMP_TO_EDGE)
CF_ENUM(TextureWrap, 7, MIRROR_ONCE_BORDER)
CF_ENUM(TextureWrap, 8, MIRROR_ONCE_CLAMP)

// TEXTURE_ADDRESS zfunc (CELL_GCM_TEXTURE_ZFUNC_*): with a depth format and
// NEVER < zfunc < ALWAYS the fetch is a shadow compare.
CF_ENUM(TextureZfunc, 0, NEVER)
CF_ENUM(TextureZfunc, 1, LESS)
CF_ENUM(TextureZfunc, 2, EQUAL)
CF_ENUM(TextureZfunc, 3, LEQUAL)
CF_ENUM(TextureZfunc, 4, GREATER)
CF_ENUM(TextureZfunc, 5, NOTEQUAL)
CF_ENUM(TextureZfunc, 6, GEQUAL)
CF_ENUM(TextureZfunc, 7, ALWAYS)

CF_ENUM(TextureMinFilter, 1, NEAREST)
CF_ENUM(TextureMinFilter, 2, LINEAR)
CF_ENUM(TextureMinFilter, 3, NEAREST_NEAREST)
CF_ENUM(TextureMinFilter, 4, LINEAR_NEAREST)
CF_ENUM(TextureMinFilter, 5, NEAREST_LINEAR)
CF_ENUM(TextureMinFilter, 6, LINEAR_LINEAR)
CF_ENUM(TextureMinFilter, 7, CONVOLUTION_MIN)

CF_ENUM(TextureMagFilter, 1, NEAREST)
CF_ENUM(TextureMagFilter, 2, LINEAR)
CF_ENUM(TextureMagFilter, 4, CONVOLUTION_MAG)

// TEXTURE_FILTER bits 14:13: the convolution kernel; QUINCUNX is Killzone 2's resolve filter.
CF_ENUM(TextureConvolution, 0, NONE)
CF_ENUM(TextureConvolution, 1, QUINCUNX)
CF_ENUM(TextureConvolution, 2, GAUSSIAN)
CF_ENUM(TextureConvolution, 3, QUINCUNX_ALT)

CF_ENUM(Surface2dFormat, 0x04, R5G6B5)
CF_ENUM(Surface2dFormat, 0x0A, A8R8G8B8)
CF_ENUM(Surface2dFormat, 0x0B, Y32)

CF_ENUM(ContextSurface, 0x313371C3, SURFACE2D)
CF_ENUM(ContextSurface, 0x31337A73, SWIZZLE2D)

CF_ENUM(TransferConversion, 0, DITHER)
CF_ENUM(TransferConversion, 1, TRUNCATE)
CF_ENUM(TransferConversion, 2, SUBTRACT_TRUNCATE)

CF_ENUM(TransferScaleFormat, 0x01, A1R5G5B5)
CF_ENUM(TransferScaleFormat, 0x02, X1R5G5B5)
CF_ENUM(TransferScaleFormat, 0x03, A8R8G8B8)
CF_ENUM(TransferScaleFormat, 0x04, X8R8G8B8)
CF_ENUM(TransferScaleFormat, 0x05, CR8YB8CB8YA8)
CF_ENUM(TransferScaleFormat, 0x06, YB8CR8YA8CB8)
CF_ENUM(TransferScaleFormat, 0x07, R5G6B5)
CF_ENUM(TransferScaleFormat, 0x08, Y8)
CF_ENUM(TransferScaleFormat, 0x09, AY8)
CF_ENUM(TransferScaleFormat, 0x0A, EYB8ECR8EYA8ECB8)
CF_ENUM(TransferScaleFormat, 0x0B, ECR8EYB8ECB8EYA8)
CF_ENUM(TransferScaleFormat, 0x0C, A8B8G8R8)
CF_ENUM(TransferScaleFormat, 0x0D, X8B8G8R8)

CF_ENUM(TransferOperation, 0, SRCCOPY_AND)
CF_ENUM(TransferOperation, 1, ROP_AND)
CF_ENUM(TransferOperation, 2, BLEND_AND)
CF_ENUM(TransferOperation, 3, SRCCOPY)
CF_ENUM(TransferOperation, 4, SRCCOPY_PREMULT)
CF_ENUM(TransferOperation, 5, BLEND_PREMULT)

CF_ENUM(TransferOrigin, 1, CENTER)
CF_ENUM(TransferOrigin, 2, CORNER)

CF_ENUM(TransferInterpolator, 0, ZOH)
CF_ENUM(TransferInterpolator, 1, FOH)
