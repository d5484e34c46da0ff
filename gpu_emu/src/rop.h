// The ROP: colour formats, channel masks and blending — what happens to a sample's colour once it
// passed every test. Private to gpu_emu/src; the tile rasterizer's SIMD ROP for 8-bit targets
// (raster_tile.cpp) computes the same bits four pixels at a time.
#pragma once

#include <cstdint>

#include "raster_internal.h"

namespace cf::gpu::raster {

// A sample of the colour surface format as RGBA floats, and back through a channel mask
// (bit 0 R, 1 G, 2 B, 3 A). A8R8G8B8 (and X8R8G8B8), F_W16Z16Y16X16, F_W32Z32Y32X32, F_X32.
void readColor(uint32_t format, const uint8_t* p, float out[4]);
void writeColor(uint32_t format, uint8_t* p, const float in[4], uint32_t mask);

// Every CELL_GCM blend factor on RGBA, and the equations ADD, SUBTRACT, REVERSE_SUBTRACT, MIN,
// MAX (the signed variants blend as ADD).
void blendFactor(uint32_t f, const float src[4], const float dst[4], const float constant[4], float out[4]);
float blendEquation(uint32_t eq, float s, float sf, float d, float df);

// SET_COLOR_MASK (B bit 0, G 8, R 16, A 24) and SET_COLOR_MASK_MRT (A R G B per target from
// bit 4) as RGBA masks.
uint32_t rgbaMaskFromColorMask(uint32_t m);
uint32_t rgbaMaskFromMrt(uint32_t m, uint32_t target);

// One sample of target `tg` at `dst`: blend (additive and alpha on 8-bit targets, otherwise
// every factor and equation), mask, format.
void ropSample(const RasterContext& rc, const Target& tg, uint8_t* dst, const float src[4]);

}  // namespace cf::gpu::raster
