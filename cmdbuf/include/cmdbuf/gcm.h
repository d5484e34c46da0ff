// Typed GCM helpers: the state blocks every pass writes (surfaces, viewport, scissor, transform
// constants, a 2D texture unit, a stencil face, blending, draws), each written in one place, in
// the shape of libgcm's cellGcmSet* (PSL1GHT's rsxSetSurface, rsxSetViewport, …).
//
// They live in cmdbuf::gcm, next to the libgcm constants (gcm::CompareFunc::LEQUAL): libgcm is
// those constants plus these functions, so a call reads as it would on the console
// (gcm::setSurface(w, desc) ~ cellGcmSetSurface(ctx, &surface)). The constants' tables are
// nested namespaces named after the field (CamelCase nouns); the helpers are verbs, so the two
// never collide.
//
// Every helper writes a known number of command words, given as a constexpr constant or a
// constexpr function of its arguments (k*Words / *Words()), so a caller that must know how much
// it writes (the commands that read embedded data, SubListWriter::embedData) computes it instead
// of guessing. A helper returns false when the writer had no room (CommandWriter::put). Each
// register is written with its own packet (header + value), as the writers did before, except
// the arrays (viewport, constants) and the draw words, which go in one packet each.
//
// Packets never straddle: with a writer that chains (SubListWriter), a helper's packets may land
// in two chunks, its packets never. The back-end label is one packet, so the chain prologue
// (itself a label write) can never come between its offset and its release.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "cmdbuf/writer.h"

namespace cmdbuf::gcm {

// One register write: header + value.
inline constexpr size_t kPutWords = CommandWriter::wordsForMethod();

// ---- surfaces (cellGcmSetSurface) ------------------------------------------------------------
struct SurfaceDesc {
    uint32_t colorFormat = SurfaceColorFormat::A8R8G8B8;
    uint32_t depthFormat = SurfaceDepthFormat::Z24S8;
    uint32_t type = SurfaceType::PITCH;
    uint32_t antialias = SurfaceAntialias::CENTER_1;
    uint32_t target = SurfaceTarget::TARGET_0;  // which of A–D are drawn to (NONE: depth only)
    std::array<uint32_t, 4> colorOffset{};      // A, B, C, D: local-memory offsets
    std::array<uint32_t, 4> colorPitch{};       // bytes per row (a disabled target's is not used)
    uint32_t zetaOffset = 0;
    uint32_t zetaPitch = 0;
    uint32_t x = 0, y = 0, width = 0, height = 0;  // the surface clip
};
// FORMAT, COLOR_TARGET, the four colour offsets and pitches, zeta offset and pitch, clip H and V:
// every surface register, so no state of a previous surface survives.
inline constexpr size_t kSetSurfaceWords = 14 * kPutWords;
bool setSurface(CommandWriter& w, const SurfaceDesc& s);

// The surface anti-aliasing mode for 1, 2 or 4 samples (DIAGONAL_CENTERED_2, SQUARE_CENTERED_4).
constexpr uint32_t antialiasFor(uint32_t samples) {
    return samples == 4 ? SurfaceAntialias::SQUARE_CENTERED_4
         : samples == 2 ? SurfaceAntialias::DIAGONAL_CENTERED_2
                        : SurfaceAntialias::CENTER_1;
}

// ---- viewport and scissor (cellGcmSetViewport, cellGcmSetScissor) ----------------------------
// The viewport transform of the rectangle at (x, y), window y down (the scale's y is negative),
// depth [zMin, zMax]: VIEWPORT_SCALE and VIEWPORT_OFFSET, one packet of four each.
inline constexpr size_t kSetViewportWords = 2 * CommandWriter::wordsForData(4);
bool setViewport(CommandWriter& w, float x, float y, float width, float height, float zMin = 0.0f, float zMax = 1.0f);

inline constexpr size_t kSetScissorWords = 2 * kPutWords;
bool setScissor(CommandWriter& w, uint32_t x, uint32_t y, uint32_t width, uint32_t height);

// A pass's render target: setSurface, then the scissor and the viewport of the surface's clip
// rectangle (depth [0, 1]) — the state block a pass starts with.
inline constexpr size_t kSetRenderTargetWords = kSetSurfaceWords + kSetScissorWords + kSetViewportWords;
bool setRenderTarget(CommandWriter& w, const SurfaceDesc& s);

// ---- transform constants (cellGcmSetVertexProgramParameterBlock) -----------------------------
// `values` (raw words or floats) into the vertex program's constants from vec4 slot `slot`: per
// 32 words (8 vec4) a TRANSFORM_CONSTANT_LOAD, then a packet of the words. Any count works; a
// count that is not a multiple of 4 leaves the last vec4's other lanes as they were.
inline constexpr size_t kConstantsPerLoad = 32;
constexpr size_t transformConstantWords(size_t count) {
    const size_t loads = (count + kConstantsPerLoad - 1) / kConstantsPerLoad;
    return loads * (kPutWords + 1) + count;
}
bool setTransformConstants(CommandWriter& w, uint32_t slot, std::span<const uint32_t> values);
bool setTransformConstants(CommandWriter& w, uint32_t slot, std::span<const float> values);

// ---- a 2D texture unit (cellGcmSetTexture + cellGcmSetTextureAddress/Control/Filter) ----------
struct TextureDesc {
    uint32_t offset = 0;
    uint32_t location = LocationPlus1::LOCAL;
    uint32_t format = TextureFormat::A8R8G8B8;
    uint32_t width = 0, height = 0;
    uint32_t pitch = 0;   // bytes per row; 0: width × 4
    uint32_t levels = 1;  // mipmap levels
    uint32_t wrap = TextureWrap::CLAMP_TO_EDGE;  // s, t and r
    uint32_t zfunc = TextureZfunc::NEVER;        // depth formats: the shadow compare (NEVER: raw)
    uint32_t minFilter = TextureMinFilter::NEAREST;
    uint32_t magFilter = TextureMagFilter::NEAREST;
    uint32_t convolution = TextureConvolution::NONE;
    uint32_t maxLod = 12 * 256;  // 4.8 fixed point
};
// OFFSET, FORMAT (pitch-linear, 2D), ADDRESS, CONTROL0 (enabled), FILTER, IMAGE_RECT, CONTROL3.
inline constexpr size_t kBindTexture2DWords = 7 * kPutWords;
bool bindTexture2D(CommandWriter& w, uint32_t unit, const TextureDesc& t);

// ---- stencil (cellGcmSetStencilFunc/Mask/Op, front or back face) -----------------------------
struct StencilFace {
    uint32_t func = CompareFunc::ALWAYS;
    uint32_t ref = 0;
    uint32_t funcMask = 0xFF;
    uint32_t writeMask = 0xFF;
    uint32_t fail = StencilOp::KEEP;
    uint32_t zfail = StencilOp::KEEP;
    uint32_t zpass = StencilOp::KEEP;
};
// FUNC, FUNC_REF, FUNC_MASK, MASK, OP_FAIL, OP_ZFAIL, OP_ZPASS of one face (not the test enable).
inline constexpr size_t kSetStencilFaceWords = 7 * kPutWords;
bool setStencilFace(CommandWriter& w, const StencilFace& f, bool back = false);

// ---- blending (cellGcmSetBlendEnable/Func/Equation) ------------------------------------------
struct BlendDesc {
    bool enable = false;
    uint32_t srcRgb = BlendFactor::ONE, srcAlpha = BlendFactor::ONE;
    uint32_t dstRgb = BlendFactor::ZERO, dstAlpha = BlendFactor::ZERO;
    uint32_t equationRgb = BlendEquation::FUNC_ADD, equationAlpha = BlendEquation::FUNC_ADD;
};
// BLEND_ENABLE, FUNC_SFACTOR, FUNC_DFACTOR, EQUATION.
inline constexpr size_t kSetBlendWords = 4 * kPutWords;
bool setBlend(CommandWriter& w, const BlendDesc& b);

// ---- draws (cellGcmSetDrawArrays, cellGcmSetDrawIndexArray) ----------------------------------
// BEGIN(primitive), the draw words (256 vertices or indices each) in non-increasing packets of
// at most 2047 words (one plain write when there is a single word), END(END). The index array is
// bound by the caller (SET_INDEX_ARRAY_ADDRESS / DMA).
inline constexpr uint32_t kVerticesPerDrawWord = 256;
constexpr size_t drawWords(uint32_t count) {
    const size_t batches = (count + kVerticesPerDrawWord - 1) / kVerticesPerDrawWord;
    return 2 * kPutWords + CommandWriter::wordsForData(batches);
}
// How many draw words (batches of 256) `words` words of packets hold at the most.
constexpr uint32_t drawBatchesIn(size_t words) {
    const size_t packets = (words + kMaxPacketCount) / (kMaxPacketCount + 1);
    return words > packets ? static_cast<uint32_t>(words - packets) : 0u;
}
bool drawArrays(CommandWriter& w, uint32_t primitive, uint32_t first, uint32_t count);
// A draw longer than the writer's chunk is written packet by packet, each filling what is left
// of the chunk, so a chaining writer continues it in the next chunk (drawWords() is then exceeded
// by one header per chunk boundary).
bool drawIndexed(CommandWriter& w, uint32_t primitive, uint32_t first, uint32_t count);

// ---- labels (cellGcmSetWriteBackEndLabel) -----------------------------------------------------
// SET_SEMAPHORE_OFFSET and BACK_END_WRITE_SEMAPHORE_RELEASE (consecutive registers) as one packet.
inline constexpr size_t kBackEndLabelWords = CommandWriter::wordsForData(2);
bool writeBackEndLabel(CommandWriter& w, uint32_t offset, uint32_t value);

}  // namespace cmdbuf::gcm
