// The command writers the passes share: constants, surfaces, textures, draws, the pass-end label.
// Each takes what it writes from explicitly.
#pragma once

#include <algorithm>
#include <bit>
#include <cstdint>
#include <span>
#include <vector>

#include <glm/glm.hpp>

#include "allocator/allocator.h"
#include "cmdbuf/args.h"
#include "cmdbuf/gcm.h"
#include "common/check.h"
#include "common/error.h"
#include "passes/passes.h"
#include "programs.h"

namespace cf::render {

namespace gcm = cmdbuf::gcm;

inline uint32_t f2u(float f) { return std::bit_cast<uint32_t>(f); }

void pushRows(std::vector<float>& out, const glm::mat4& m, int rows = 4);
void pushRows3(std::vector<float>& out, const glm::mat3& m);

// The G-buffer's surfaces (4 × A8R8G8B8 MRT + D24S8, the AA mode), clip, scissor and viewport.
gcm::SurfaceDesc gbufferSurface(const RenderOptions& opt, const Layout& layout);
bool surfaceGBuffer(cmdbuf::CommandWriter& w, const RenderOptions& opt, const Layout& layout);
// A texture of the frame's resources as a texture unit reads it: pitch-linear A8R8G8B8 (or
// `format`), all its levels, the same wrap on s, t, r; bilinear (nearest mip) or nearest.
gcm::TextureDesc textureDesc(const GpuTexture& t, bool linearFilter, uint32_t wrap, uint32_t format = gcm::TextureFormat::A8R8G8B8);
inline bool bindTexture(cmdbuf::CommandWriter& w, uint32_t unit, const GpuTexture& t, bool linearFilter, uint32_t wrap,
                        uint32_t format = gcm::TextureFormat::A8R8G8B8) {
    return gcm::bindTexture2D(w, unit, textureDesc(t, linearFilter, wrap, format));
}
// The G-buffer as the light programs read it: unit 0 depth (raw, no compare), 1–3 RT1–RT3, all
// super-sampled, nearest.
inline constexpr size_t kBindGBufferWords = 4 * gcm::kBindTexture2DWords;
bool bindGBuffer(cmdbuf::CommandWriter& w, const RenderOptions& opt, const Layout& layout);
// The back-end label that ends pass `p` (its value: the observer's pass index).
Status passEnd(alloc::SubListWriter& w, uint32_t p);
// A full-screen triangle from `vertexBuffer` (z = w: the far plane), with the bound program.
inline constexpr size_t kFullScreenTriangleWords = gcm::kPutWords * (3 + kAttrBaked) + gcm::drawWords(3);
bool fullScreenTriangle(cmdbuf::CommandWriter& w, uint32_t vertexBuffer);

// A depth-only shadow map: `size`² D24S8 at `zetaOffset` as the target (viewport depth `zMin` …
// `zMax`), no depth bounds, stencil, blend or colour; depth LESS with writes, no culling; cleared
// to the far plane; the null program and vertex program `vertexProgram` reading attribute 0 only.
bool shadowMapTarget(cmdbuf::CommandWriter& c, uint32_t zetaOffset, uint32_t size, uint32_t vertexProgram, float zMin = 0.0f,
                     float zMax = 1.0f);
// One shadow caster: `constants` from transform slot 0, its mesh's positions, its triangles.
bool drawCaster(cmdbuf::CommandWriter& c, const GpuMesh& mesh, std::span<const float> constants);

// An indexed TRIANGLES draw with its fragment program `desc` embedded in the chunk of the
// commands that read it (docs/ALLOCATOR.md "Root cause"): the object's state (the `stateWords`
// words `writeState` writes, computed; SubListWriter::embed checks), SET_SHADER_PROGRAM, the
// draw. A draw too long for one chunk is split into several draws of consecutive index ranges,
// each with its own copy of the descriptor; the triangles and their order are the same, so is
// the image.
template <typename WriteState>
inline Status drawIndexedWithProgram(alloc::SubListWriter& w, std::span<const uint32_t> desc, uint32_t indexCount,
                                     uint32_t stateWords, const WriteState& writeState) {
    namespace a = cmdbuf::args;
    const uint32_t chunkWords = w.lastChunk().words;
    // What one chunk leaves for the draw words: the tail, the prologue, the data and its JUMP,
    // SET_SHADER_PROGRAM, BEGIN and END.
    const int64_t room = int64_t{chunkWords} - 1 - 2 * alloc::CommandAllocator::kSyncWords - static_cast<int64_t>(desc.size()) - 1 -
                         static_cast<int64_t>(gcm::kPutWords + gcm::drawWords(0));
    auto piece = [](int64_t budget) { return budget > 2 ? gcm::drawBatchesIn(static_cast<size_t>(budget)) : 1u; };
    uint32_t first = 0;
    bool withState = true;
    for (uint32_t left = (indexCount + 255) / 256; left > 0 || withState;) {
        const uint32_t prefix = withState ? stateWords : 0;
        const uint32_t n = std::min(left, piece(room - prefix));
        const uint32_t count = std::min(n * gcm::kVerticesPerDrawWord, indexCount - first);
        const uint32_t consumer = prefix + static_cast<uint32_t>(gcm::kPutWords + gcm::drawWords(count));
        const bool state = withState;
        Status s = w.embed(desc, consumer, [&](cmdbuf::CommandWriter& c, uint32_t io) {
            return (!state || writeState(c)) &&
                   c.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::MAIN, .offset = io}) &&
                   gcm::drawIndexed(c, gcm::Primitive::TRIANGLES, first, count);
        });
        if (!s) return s;
        withState = false;
        first += count;
        left -= n;
    }
    return {};
}

}  // namespace cf::render
