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
#include "common/check.h"
#include "common/error.h"
#include "passes/passes.h"

namespace cf::render {

inline uint32_t f2u(float f) { return std::bit_cast<uint32_t>(f); }

// Writes `floats` (a multiple of 4) into transform constants from `slot`: SET_TRANSFORM_CONSTANT
// takes 8 vec4 per packet after a LOAD.
bool putConstants(cmdbuf::CommandWriter& w, uint32_t slot, std::span<const float> floats);
inline uint32_t constantWords(size_t floats) { return static_cast<uint32_t>((floats + 31) / 32 * 2 + floats + (floats + 31) / 32); }

void pushRows(std::vector<float>& out, const glm::mat4& m, int rows = 4);
void pushRows3(std::vector<float>& out, const glm::mat3& m);

// The G-buffer's surfaces (4 × A8R8G8B8 MRT + D24S8, the AA mode), clip, scissor and viewport.
Status surfaceGBuffer(cmdbuf::CommandWriter& w, const RenderOptions& opt, const Layout& layout);
bool bindTexture(cmdbuf::CommandWriter& w, uint32_t unit, const GpuTexture& t, bool linearFilter, uint32_t wrap,
                 uint32_t format = cmdbuf::gcm::TextureFormat::A8R8G8B8);
// The G-buffer as the light programs read it: unit 0 depth (raw, no compare), 1–3 RT1–RT3, all
// super-sampled, nearest.
bool bindGBuffer(cmdbuf::CommandWriter& w, const RenderOptions& opt, const Layout& layout);
// The back-end label that ends pass `p` (its value: the observer's pass index).
Status passEnd(alloc::SubListWriter& w, uint32_t p);
// A full-screen triangle from `vertexBuffer` (z = w: the far plane), with the bound program.
Status fullScreenTriangle(alloc::SubListWriter& w, uint32_t vertexBuffer);

// DRAW_INDEX_ARRAY words (256 indices each) for `indexCount` indices of the bound index array,
// in non-increasing packets that fit the block (chaining when it fills), then END.
Status drawIndexedAndEnd(alloc::SubListWriter& w, uint32_t indexCount);

// An indexed TRIANGLES draw with its fragment program `desc` embedded in the chunk of the
// commands that read it (docs/ALLOCATOR.md "Root cause"): the object's state (`stateWords` words
// from `writeState`), SET_SHADER_PROGRAM, BEGIN, the DRAW_INDEX_ARRAY words, END. A draw too long
// for one chunk is split into several draws of consecutive index ranges, each with its own copy of
// the descriptor; the triangles and their order are the same, so is the image.
template <typename WriteState>
inline Status drawIndexedWithProgram(alloc::SubListWriter& w, std::span<const uint32_t> desc, uint32_t indexCount,
                                     uint32_t stateWords, const WriteState& writeState) {
    namespace a = cmdbuf::args;
    namespace gcm = cmdbuf::gcm;
    using cmdbuf::Method;
    const uint32_t chunkWords = w.lastChunk().words;
    // What one chunk leaves for the draw words: the tail, the prologue, the data and its JUMP,
    // SET_SHADER_PROGRAM + BEGIN + END, a packet header per 2047 words.
    const int64_t room = int64_t{chunkWords} - 1 - 2 * alloc::CommandAllocator::kSyncWords - static_cast<int64_t>(desc.size()) - 1 - 6;
    auto piece = [](int64_t budget) { return budget > 2 ? static_cast<uint32_t>(budget - (budget + 2047) / 2048) : 1u; };
    uint32_t first = 0;
    std::vector<uint32_t> words;
    bool withState = true;
    for (uint32_t left = (indexCount + 255) / 256; left > 0 || withState;) {
        const uint32_t prefix = withState ? stateWords : 0;
        const uint32_t n = std::min(left, piece(room - prefix));
        const uint32_t drawWords = n + (n + 2046) / 2047;
        const uint32_t consumer = prefix + 6 + drawWords;
        auto io = w.embedData(desc, consumer);
        if (!io) return io.error();
        if (Status s = w.ensure(consumer); !s) return s;  // reserved with the data: never chains here
        cmdbuf::CommandWriter& c = w.writer();
        if (withState) CHECK(writeState(c));
        withState = false;
        CHECK(c.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::MAIN, .offset = *io}) &&
              c.put(a::NV4097_SET_BEGIN_END{.primitive = gcm::Primitive::TRIANGLES}));
        for (uint32_t done = 0; done < n;) {
            const uint32_t k = std::min<uint32_t>(n - done, 2047);
            words.clear();
            for (uint32_t i = 0; i < k; ++i) {
                const uint32_t count = std::min<uint32_t>(256, indexCount - first);
                words.push_back(a::NV4097_DRAW_INDEX_ARRAY{.first = first, .count = count}.pack());
                first += count;
            }
            CHECK(c.putNonIncreasing(Method::NV4097_DRAW_INDEX_ARRAY, 0, words));
            done += k;
        }
        CHECK(c.put(a::NV4097_SET_BEGIN_END{.primitive = gcm::Primitive::END}));
        left -= n;
    }
    return {};
}

}  // namespace cf::render
