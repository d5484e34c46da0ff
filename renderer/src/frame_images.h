// The frame's images read back from the RSX's local memory: the LDR image, the resolved light
// accumulation and the G-buffer's channels (docs/RENDERER.md "Outputs"), and their hashes.
#pragma once

#include <cstddef>
#include <cstdint>

#include "frame_resources.h"
#include "gpu_emu/memory.h"
#include "renderer/frame.h"

namespace cf::render {

// FNV-1a over `bytes` bytes, continuing from `h`.
uint64_t fnv1a(const void* data, size_t bytes, uint64_t h = 0xCBF29CE484222325ull);

// Reads the images into `out`; `gbufferHash` covers every sample of every G-buffer surface.
void readImages(const gpu::RsxMemory& mem, const Layout& layout, const RenderOptions& opt, FrameImages& out,
                uint64_t& gbufferHash);

// The LDR image's hash (image_hash) without reading the other images back.
uint64_t ldrHash(const gpu::RsxMemory& mem, const Layout& layout, const RenderOptions& opt);

}  // namespace cf::render
