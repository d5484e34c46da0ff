// Shader programs: the RSX's "microcode", as native C++ functions registered with an Rsx.
//
// Vertex programs are selected by NV4097_SET_TRANSFORM_PROGRAM_START (the value is the slot a
// program is registered at). They read the vertex's attributes (fetched and converted to float4
// per SET_VERTEX_DATA_ARRAY_FORMAT; missing components are 0, 0, 0, 1) and the 468 transform
// constants (SET_TRANSFORM_CONSTANT_LOAD / SET_TRANSFORM_CONSTANT), and write the clip-space
// position (x, y, z in [−w, w] inside the frustum) and up to kMaxVaryings float4 varyings.
//
// Fragment programs are selected by NV4097_SET_SHADER_PROGRAM, which points at a descriptor in
// simulated memory:
//     u32 programId;  u32 constantCount;  f32 constants[constantCount][4];
// read when the draw executes, so SPU code can patch a program's constants in memory. A program
// runs on one 2×2 quad at a time (pixels 0 1 / 2 3, row-major; SoA layout below): one call per
// quad, not per pixel. It may sample textures (quadSample / quadCompare), write up to 4 colour
// outputs and kill pixels. programId 0 — or no SET_SHADER_PROGRAM — is the null program: depth
// and stencil only, no colour writes.
#pragma once

#include <cstdint>
#include <memory>
#include <unordered_map>

namespace cf::gpu {

inline constexpr uint32_t kMaxVaryings = 10;
inline constexpr uint32_t kVertexAttributes = 16;
inline constexpr uint32_t kTransformConstants = 468;
inline constexpr uint32_t kMaxColorTargets = 4;

struct VertexIn {
    float attr[kVertexAttributes][4];
};

struct VertexOut {
    float position[4];                 // clip space
    float varyings[kMaxVaryings][4];
};

using VertexProgramFn = void (*)(const VertexIn& in, const float* constants, VertexOut& out);

struct VertexProgram {
    const char* name = "";
    VertexProgramFn fn = nullptr;
    uint32_t varyings = 0;             // how many varyings it writes (the rest are not interpolated)
};

class QuadTextures;  // the draw's bound texture units (gpu_emu internal)

struct FragmentQuad {
    // Inputs, interpolated perspective-correctly at each pixel's centre.
    float varyings[kMaxVaryings][4][4];  // [varying][component][pixel]
    float x[4], y[4];                    // window position of the pixel centres
    float z[4];                          // window depth in [0, 1]
    bool frontFacing = true;
    uint8_t covered = 0;                 // pixels with at least one covered sample (others are helpers)
    const float* constants = nullptr;    // the descriptor's constants, 4 floats each
    uint32_t constantCount = 0;
    QuadTextures* textures = nullptr;

    // Outputs.
    float color[kMaxColorTargets][4][4];  // [target][component][pixel]
    uint8_t kill = 0;                     // pixels the program killed (bit i = pixel i)
};

using FragmentProgramFn = void (*)(FragmentQuad& quad);

struct FragmentProgram {
    const char* name = "";
    FragmentProgramFn fn = nullptr;
    uint32_t varyings = 0;     // varyings it reads
    bool mayKill = false;      // disables early depth/stencil writes
};

// Sampling from a fragment program (unit 0..15, as set up by NV4097_SET_TEXTURE_*): one call per
// quad; LOD from the quad's coordinate differences. out[pixel] = {r, g, b, a}.
void quadSample(FragmentQuad& q, uint32_t unit, const float u[4], const float v[4], float out[4][4]);
// Hardware PCF: depth texture with zfunc; out[pixel] = bilinear-weighted fraction passing.
void quadCompare(FragmentQuad& q, uint32_t unit, const float u[4], const float v[4], const float ref[4], float out[4]);

// The programs an Rsx can run. Register everything before the first draw; lookups are then
// read-only and safe from the raster threads.
class ProgramRegistry {
public:
    void addVertex(uint32_t slot, const VertexProgram& p) { m_vertex[slot] = p; }
    void addFragment(uint32_t id, const FragmentProgram& p) { m_fragment[id] = p; }
    const VertexProgram* vertex(uint32_t slot) const {
        auto it = m_vertex.find(slot);
        return it == m_vertex.end() ? nullptr : &it->second;
    }
    const FragmentProgram* fragment(uint32_t id) const {
        auto it = m_fragment.find(id);
        return it == m_fragment.end() ? nullptr : &it->second;
    }

private:
    std::unordered_map<uint32_t, VertexProgram> m_vertex;
    std::unordered_map<uint32_t, FragmentProgram> m_fragment;
};

}  // namespace cf::gpu
