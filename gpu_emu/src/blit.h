// The NV3089 scaled-image blit (with its NV3062 destination surface), used for MSAA resolves and
// downsamples. Executed by the back end when NV3089_IMAGE_IN is written.
//
// Semantics (RPCS3 rsx_methods / nv3089 docs): destination pixels (x, y) of the rectangle
// IMAGE_OUT_POINT/SIZE, intersected with CLIP_POINT/SIZE, are filled from the source image
// (NV3089_SET_CONTEXT_DMA_IMAGE location, IMAGE_IN_OFFSET, IMAGE_IN_FORMAT pitch, IMAGE_IN_SIZE)
// at source coordinate  s = in_x + (x − out_x + 0.5) · ds_dx − 0.5  (likewise t with dt_dy),
// where ds_dx = DS_DX / 2^20 is source texels per destination pixel and in_x = IMAGE_IN.x / 16.
// Interpolator ZOH = nearest, FOH = bilinear (so a 2:1 FOH step is the 2-sample box average,
// and 2:1 in both axes the 4-sample one). The destination is NV3062_SET_OFFSET_DESTIN in
// NV3062_SET_CONTEXT_DMA_IMAGE_DESTIN, pitch NV3062_SET_PITCH.destin, format NV3062_SET_COLOR_FORMAT.
// Formats: A8R8G8B8 / X8R8G8B8 source, A8R8G8B8 destination (uint32 0xAARRGGBB, host-endian).
#pragma once

#include <cstdint>
#include <string>

#include "cmdbuf/method.h"
#include "gpu_emu/memory.h"

namespace cf::gpu {

struct BlitState {
    Location srcLocation = Location::kLocal;
    uint32_t srcOffset = 0, srcPitch = 0, srcWidth = 0, srcHeight = 0, srcFormat = 0;
    float inX = 0, inY = 0;                  // IMAGE_IN point (12.4 fixed, as pixels)
    double dsdx = 1, dtdy = 1;               // source texels per destination pixel
    bool bilinear = false;                   // FOH
    uint32_t clipX = 0, clipY = 0, clipW = 0, clipH = 0;
    uint32_t outX = 0, outY = 0, outW = 0, outH = 0;
    Location dstLocation = Location::kLocal;
    uint32_t dstOffset = 0, dstPitch = 0, dstFormat = 0;
    // The raw handles and mode behind the fields above, kept so executeBlit can name what it
    // does not support. fromRegisters derives srcLocation / dstLocation from the two context
    // DMAs; a state built by hand may leave these at their defaults and set the locations.
    uint32_t srcContextDma = cmdbuf::gcm::ContextDma::MEMORY_FRAME_BUFFER;
    uint32_t dstContextDma = cmdbuf::gcm::ContextDma::MEMORY_FRAME_BUFFER;
    uint32_t contextSurface = cmdbuf::gcm::ContextSurface::SURFACE2D;  // NV3089_SET_CONTEXT_SURFACE
    uint32_t operation = cmdbuf::gcm::TransferOperation::SRCCOPY;      // NV3089_SET_OPERATION

    // From the raw register file (16384 words by register address / 4).
    static BlitState fromRegisters(const uint32_t* regs);
};

struct BlitResult {
    bool ok = true;
    std::string error;  // what is wrong (bad address, unsupported format …) when !ok
    uint64_t pixels = 0;
};

// Bounds-checks every source and destination range before touching memory.
BlitResult executeBlit(const BlitState& state, RsxMemory& memory);

}  // namespace cf::gpu
