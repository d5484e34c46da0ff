// The frame's GPU resources in the RSX's local memory (docs/RENDERER.md): the layout of the
// surfaces, then the scene's uploads — textures with their mip chains, interleaved meshes, baked
// vertex light —, the full-screen triangle and the light volumes' meshes. The surfaces (the
// G-buffer, the shadow maps, the post targets) are the frame graph's (frame_passes.h).
#pragma once

#include <cstdint>
#include <vector>

#include "gpu_emu/memory.h"
#include "renderer/frame.h"
#include "renderer/scene.h"

namespace cf::render {

// Where the frame's surfaces live in local memory.
struct Layout {
    uint32_t sx = 1, sy = 1;  // samples across and down a pixel in the super-sampled layout
    uint32_t colorPitch = 0, zetaPitch = 0;
    uint32_t rt[4] = {}, zeta = 0, ldr = 0;
    uint32_t hdr = 0;         // the resolved frame, RGBA16F linear radiance, W × H, pitch W · 8
    uint32_t sunShadow = 0;   // RenderOptions::sunShadowLayer's target (same layout as RT0); 0 = none
    // RenderOptions::particlesHalfRes: the half-size particles and view depth (RGBA16F,
    // ceil(W / 2) × ceil(H / 2), pitch · 8); 0 = none.
    uint32_t particlesHalf = 0, particlesDepth = 0;
    uint32_t end = 0;         // the first byte after the surfaces (4 KiB aligned)
};

struct GpuTexture {
    uint32_t offset = 0, width = 0, height = 0, levels = 1;
};
struct GpuMesh {
    uint32_t vertices = 0, indices = 0;
    uint32_t indexCount = 0, vertexCount = 0;
};

// The grading pass's 3D LUT as a 2D strip (N² × N texels, RGBA16F; slice b at x = b · N).
struct GpuLut {
    uint32_t offset = 0, size = 0;
    float domainMin[3] = {0, 0, 0}, invRange[3] = {1, 1, 1};
};

struct FrameResources {
    Layout layout;
    std::vector<GpuTexture> textures;
    std::vector<GpuMesh> meshes;
    std::vector<uint32_t> baked;  // per object: local offset of its baked stream (0 = none)
    uint32_t fullScreenVb = 0;
    uint32_t sphereVb = 0, sphereIb = 0, sphereIndices = 0, coneVb = 0, coneIb = 0, coneIndices = 0;
    std::vector<uint32_t> sunMaps;     // per shadowed sun cascade: local offset of its map (the frame graph's)
    GpuLut lut;                        // RenderOptions::grading (uploaded once, after the scene)
    uint32_t uploadEnd = 0;            // the first byte after the scene's uploads
    std::vector<uint32_t> shadowMaps;  // per light: local offset of its shadow map (0 = none; placed by the frame graph)
    // The film grain's main-memory image (RenderOptions::grainOn = kSpu; host null otherwise): W × H
    // A8R8G8B8 rows of `grainPitch` bytes at IO offset `grainIo`, the RSX's copy and the SPUs' input
    // and output. The renderer owns the memory.
    uint8_t* grainHost = nullptr;
    uint32_t grainIo = 0, grainPitch = 0;
};

// Light `index` gets a shadow map: a shadow-casting spot or Frankenstein light, shadows on.
bool shadowCandidate(const Scene& scene, const RenderOptions& opt, uint32_t index);

// The local memory the frame needs: the surfaces (placed by the frame graph, up to `layout.end`)
// and a bound on the scene's uploads.
uint64_t localMemoryNeed(const Layout& layout, const Scene& scene);

// Uploads the scene's resources after `layout.end`; they must fit `localBytes` (CHECK).
FrameResources uploadResources(gpu::RsxMemory& mem, const Scene& scene, const Layout& layout,
                               size_t localBytes);

}  // namespace cf::render
