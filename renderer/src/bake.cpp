// The load-time bake: sun visibility and sky/bounce irradiance per static vertex, SH probes for
// dynamic objects (docs/STREET.md "The bake").
//
// Visibility along a direction d is answered by an orthographic depth map of the static
// occluders seen from d: a point is unoccluded when nothing in the map is nearer to d's side than
// the point itself. One map for the sun (fine texels, PCF) and one per sky direction (coarse
// texels, one tap). Occluders are static objects that cast shadows and are not alpha-masked (a
// chain-link fence is mostly holes); dynamic objects move, so they are receivers only.
#include "renderer/bake.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <thread>
#include <vector>

#include <unistd.h>

#include "common/check.h"

namespace cf::render {
namespace {

constexpr uint32_t kBakeVersion = 3;  // bump when the method or the file layout changes (2: dynamic objects at frame 0; 3: sun-baked objects)
constexpr char kMagic[8] = {'C', 'F', 'B', 'A', 'K', 'E', '\r', '\n'};
constexpr uint32_t kMaxMapEdge = 4096;
constexpr int kMaxProbesPerAxis = 64;

// Runs fn(i) for i in [0, count) on `threads` threads, `grain` indices at a time. Results must
// not depend on which thread ran which index: callers write to disjoint outputs.
void parallelFor(size_t count, unsigned threads, size_t grain, const std::function<void(size_t, size_t)>& fn) {
    if (count == 0) return;
    threads = static_cast<unsigned>(std::min<size_t>(threads, (count + grain - 1) / grain));
    std::atomic<size_t> next{0};
    const auto worker = [&]() {
        for (size_t begin; (begin = next.fetch_add(grain)) < count;) fn(begin, std::min(begin + grain, count));
    };
    std::vector<std::thread> pool;
    for (unsigned t = 1; t < threads; ++t) pool.emplace_back(worker);
    worker();
    for (std::thread& t : pool) t.join();
}

// All static vertices in world space, and the occluders' triangles indexing them.
struct StaticGeometry {
    std::vector<glm::vec3> positions, normals;
    std::vector<size_t> firstVertex;  // per object; only meaningful for static objects
    std::vector<uint32_t> occluders;  // triangle list into positions
};

StaticGeometry gatherStatic(const Scene& scene) {
    StaticGeometry g;
    g.firstVertex.assign(scene.objects.size(), 0);
    for (size_t i = 0; i < scene.objects.size(); ++i) {
        const Object& o = scene.objects[i];
        if (o.dynamic) continue;
        CHECK(o.mesh >= 0 && static_cast<size_t>(o.mesh) < scene.meshes.size());
        const Mesh& m = scene.meshes[static_cast<size_t>(o.mesh)];
        const size_t first = g.positions.size();
        g.firstVertex[i] = first;
        const glm::mat3 normalMatrix = glm::transpose(glm::inverse(glm::mat3(o.world)));
        for (size_t v = 0; v < m.positions.size(); ++v) {
            g.positions.push_back(glm::vec3(o.world * glm::vec4(m.positions[v], 1.0f)));
            const glm::vec3 n = v < m.normals.size() ? normalMatrix * m.normals[v] : glm::vec3(0, 1, 0);
            const float len = glm::length(n);
            g.normals.push_back(len > 0.0f ? n / len : glm::vec3(0, 1, 0));
        }
        const bool masked = m.material >= 0 && static_cast<size_t>(m.material) < scene.materials.size() &&
                            scene.materials[static_cast<size_t>(m.material)].alphaMask;
        if (!o.castsShadows || masked) continue;
        for (uint32_t idx : m.indices) {
            CHECK_LT(idx, m.positions.size());
            g.occluders.push_back(static_cast<uint32_t>(first + idx));
        }
    }
    return g;
}

// An orthographic depth map looking along −dir. depth(p) = −dot(p, dir): smaller is nearer to
// the light (or the sky); each texel keeps the nearest occluder.
class DepthMap {
public:
    DepthMap(const glm::vec3& dir, const Bounds& bounds, uint32_t budgetEdge) : m_dir(glm::normalize(dir)) {
        const glm::vec3 helper = std::abs(m_dir.y) < 0.99f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
        m_right = glm::normalize(glm::cross(helper, m_dir));
        m_up = glm::cross(m_dir, m_right);
        glm::vec2 lo(std::numeric_limits<float>::infinity()), hi(-std::numeric_limits<float>::infinity());
        for (int i = 0; i < 8; ++i) {
            const glm::vec3 c((i & 1) ? bounds.max.x : bounds.min.x, (i & 2) ? bounds.max.y : bounds.min.y,
                              (i & 4) ? bounds.max.z : bounds.min.z);
            const glm::vec2 q(glm::dot(c, m_right), glm::dot(c, m_up));
            lo = glm::min(lo, q), hi = glm::max(hi, q);
        }
        const glm::vec2 extent = glm::max(hi - lo, glm::vec2(1e-3f));
        // Square texels, about budgetEdge² of them, no edge above kMaxMapEdge.
        const float budget = static_cast<float>(budgetEdge) * static_cast<float>(budgetEdge);
        m_texel = std::max({std::sqrt(extent.x * extent.y / budget), extent.x / static_cast<float>(kMaxMapEdge - 4),
                            extent.y / static_cast<float>(kMaxMapEdge - 4)});
        m_origin = lo - glm::vec2(2.0f * m_texel);  // two texels of margin
        m_width = static_cast<int>(std::ceil(extent.x / m_texel)) + 4;
        m_height = static_cast<int>(std::ceil(extent.y / m_texel)) + 4;
        m_depth.assign(static_cast<size_t>(m_width) * static_cast<size_t>(m_height), std::numeric_limits<float>::infinity());
    }

    float texel() const { return m_texel; }
    int height() const { return m_height; }
    const glm::vec3& dir() const { return m_dir; }

    // Map coordinates (texels, x right, y up) and depth of a world point.
    glm::vec3 project(const glm::vec3& p) const {
        return {(glm::dot(p, m_right) - m_origin.x) / m_texel, (glm::dot(p, m_up) - m_origin.y) / m_texel, -glm::dot(p, m_dir)};
    }

    // Rasterizes the triangles into rows [row0, row1): texel centres inside or on an edge take
    // the triangle's depth if nearer. Min is order-independent, so any split of rows or
    // triangles gives the same map.
    void rasterize(const std::vector<glm::vec3>& projected, const std::vector<uint32_t>& indices, int row0, int row1) {
        for (size_t t = 0; t + 2 < indices.size(); t += 3) {
            glm::vec3 a = projected[indices[t]], b = projected[indices[t + 1]], c = projected[indices[t + 2]];
            // Most triangles are smaller than a texel: reject those covering no texel centre
            // before any other work.
            const float minX = std::min(a.x, std::min(b.x, c.x)), maxX = std::max(a.x, std::max(b.x, c.x));
            const float minY = std::min(a.y, std::min(b.y, c.y)), maxY = std::max(a.y, std::max(b.y, c.y));
            const int x0 = std::max(0, static_cast<int>(std::ceil(minX - 0.5f)));
            const int x1 = std::min(m_width - 1, static_cast<int>(std::floor(maxX - 0.5f)));
            const int y0 = std::max(row0, static_cast<int>(std::ceil(minY - 0.5f)));
            const int y1 = std::min(row1 - 1, static_cast<int>(std::floor(maxY - 0.5f)));
            if (x0 > x1 || y0 > y1) continue;
            float area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
            if (!(std::abs(area) > 1e-12f)) continue;
            if (area < 0.0f) std::swap(b, c), area = -area;
            const float inv = 1.0f / area;
            for (int y = y0; y <= y1; ++y) {
                const float py = static_cast<float>(y) + 0.5f;
                float* row = &m_depth[static_cast<size_t>(y) * static_cast<size_t>(m_width)];
                for (int x = x0; x <= x1; ++x) {
                    const float px = static_cast<float>(x) + 0.5f;
                    const float w0 = (c.x - b.x) * (py - b.y) - (c.y - b.y) * (px - b.x);
                    const float w1 = (a.x - c.x) * (py - c.y) - (a.y - c.y) * (px - c.x);
                    const float w2 = area - w0 - w1;
                    if (w0 < 0.0f || w1 < 0.0f || w2 < 0.0f) continue;
                    const float z = (w0 * a.z + w1 * b.z + w2 * c.z) * inv;
                    row[x] = std::min(row[x], z);
                }
            }
        }
    }

    // 1 when the point at map position q (from project()) is no farther than the stored
    // occluder plus `bias`; texels outside the map are unoccluded.
    float lit(const glm::vec3& q, int dx, int dy, float bias) const {
        const int x = static_cast<int>(std::floor(q.x)) + dx, y = static_cast<int>(std::floor(q.y)) + dy;
        if (x < 0 || y < 0 || x >= m_width || y >= m_height) return 1.0f;
        return q.z <= m_depth[static_cast<size_t>(y) * static_cast<size_t>(m_width) + static_cast<size_t>(x)] + bias ? 1.0f : 0.0f;
    }

private:
    glm::vec3 m_dir, m_right, m_up;
    glm::vec2 m_origin;
    float m_texel;
    int m_width, m_height;
    std::vector<float> m_depth;
};

void renderMap(DepthMap& map, const StaticGeometry& g, unsigned threads, int bands) {
    std::vector<glm::vec3> projected(g.positions.size());
    for (size_t i = 0; i < projected.size(); ++i) projected[i] = map.project(g.positions[i]);
    const int rows = (map.height() + bands - 1) / bands;
    parallelFor(static_cast<size_t>(bands), threads, 1, [&](size_t begin, size_t end) {
        for (size_t band = begin; band < end; ++band)
            map.rasterize(projected, g.occluders, static_cast<int>(band) * rows, std::min(map.height(), static_cast<int>(band + 1) * rows));
    });
}

// Directions over the upper hemisphere, equal solid angle each (a Fibonacci spiral, uniform in y).
std::vector<glm::vec3> hemisphereDirections(uint32_t count) {
    std::vector<glm::vec3> dirs;
    constexpr double kGoldenAngle = 2.399963229728653;
    for (uint32_t i = 0; i < count; ++i) {
        const double y = 1.0 - (static_cast<double>(i) + 0.5) / static_cast<double>(count);
        const double r = std::sqrt(1.0 - y * y), phi = kGoldenAngle * static_cast<double>(i);
        dirs.emplace_back(static_cast<float>(r * std::cos(phi)), static_cast<float>(y), static_cast<float>(r * std::sin(phi)));
    }
    return dirs;
}

// tan of the angle between n and the light, for slope-scaled biases (capped: grazing receivers
// carry little weight and would otherwise need unbounded bias).
float slope(float cosine, float cap) {
    const float c = std::max(cosine, 1e-3f);
    return std::min(std::sqrt(std::max(0.0f, 1.0f - c * c)) / c, cap);
}

struct Baker {
    const Scene& scene;
    const BakeOptions& options;
    std::vector<DepthMap> sky;
    DepthMap* sun = nullptr;

    float sunVisibility(const glm::vec3& p, const glm::vec3& n) const {
        const float c = glm::dot(n, scene.sun.direction);
        if (c <= 0.0f) return 0.0f;  // facing away: no direct sun whatever is in front
        const float t = sun->texel();
        const glm::vec3 q = sun->project(p + n * (1.5f * t));  // normal offset against acne
        const int r = std::max(options.sunPcfRadius, 0);
        const float bias = t * (1.0f + static_cast<float>(r + 1) * slope(c, 8.0f));
        float sum = 0.0f;
        for (int dy = -r; dy <= r; ++dy)
            for (int dx = -r; dx <= r; ++dx) sum += sun->lit(q, dx, dy, bias);
        return sum / static_cast<float>((2 * r + 1) * (2 * r + 1));
    }

    // Irradiance at a surface point: sky where a hemisphere direction is open, the ground colour
    // where it is blocked (the occluder's bounce) and over the whole lower hemisphere.
    glm::vec3 irradiance(const glm::vec3& p, const glm::vec3& n) const {
        const float weight = 2.0f * 3.14159265f / static_cast<float>(sky.size());
        glm::vec3 e = scene.groundColor * (3.14159265f * 0.5f * (1.0f - n.y));  // lower hemisphere, analytic
        for (const DepthMap& map : sky) {
            const float c = glm::dot(n, map.dir());
            if (c <= 0.0f) continue;
            const float t = map.texel();
            const glm::vec3 q = map.project(p + n * (1.5f * t));
            const float open = map.lit(q, 0, 0, t * (1.0f + slope(c, 3.0f)));
            e += (open > 0.0f ? scene.skyColor : scene.groundColor) * (c * weight);
        }
        return e;
    }

    void probe(const glm::vec3& p, SH9& sh, float& vis) const {
        sh = SH9{};
        const float weight = 2.0f * 3.14159265f / static_cast<float>(sky.size());
        for (const DepthMap& map : sky) {
            const float t = map.texel();
            const bool open = map.lit(map.project(p), 0, 0, 2.0f * t + 0.1f) > 0.0f;
            shAddRadiance(sh, map.dir(), open ? scene.skyColor : scene.groundColor, weight);
            const glm::vec3 below(map.dir().x, -map.dir().y, map.dir().z);
            shAddRadiance(sh, below, scene.groundColor, weight);
        }
        vis = sun->lit(sun->project(p), 0, 0, 2.0f * sun->texel() + 0.05f);
    }
};

ProbeGrid probeLayout(const Bounds& bounds, float spacing) {
    ProbeGrid g;
    if (bounds.empty()) return g;
    g.bounds = bounds;
    const glm::vec3 extent = bounds.max - bounds.min;
    for (int a = 0; a < 3; ++a)
        g.dims[a] = std::clamp(static_cast<int>(std::ceil(extent[a] / std::max(spacing, 0.1f))) + 1, 2, kMaxProbesPerAxis);
    const size_t n = static_cast<size_t>(g.dims.x) * static_cast<size_t>(g.dims.y) * static_cast<size_t>(g.dims.z);
    g.sh.assign(n, SH9{});
    g.sunVisibility.assign(n, 1.0f);
    return g;
}

glm::vec3 probePosition(const ProbeGrid& g, size_t i) {
    const size_t x = i % static_cast<size_t>(g.dims.x), y = (i / static_cast<size_t>(g.dims.x)) % static_cast<size_t>(g.dims.y),
                 z = i / (static_cast<size_t>(g.dims.x) * static_cast<size_t>(g.dims.y));
    const glm::vec3 f(static_cast<float>(x) / static_cast<float>(g.dims.x - 1), static_cast<float>(y) / static_cast<float>(g.dims.y - 1),
                      static_cast<float>(z) / static_cast<float>(g.dims.z - 1));
    return g.bounds.min + (g.bounds.max - g.bounds.min) * f;
}

// ---- The cache key and file ------------------------------------------------------------------

class Hasher {
public:
    void bytes(const void* data, size_t n) {
        const auto* p = static_cast<const unsigned char*>(data);
        for (; n >= 8; p += 8, n -= 8) {
            uint64_t w;
            std::memcpy(&w, p, 8);
            mix(w);
        }
        uint64_t tail = 0;
        std::memcpy(&tail, p, n);
        mix(tail ^ (static_cast<uint64_t>(n) << 56));
    }
    template <typename T>
    void value(const T& v) { bytes(&v, sizeof(T)); }
    template <typename T>
    void array(const std::vector<T>& v) {
        value(static_cast<uint64_t>(v.size()));
        if (!v.empty()) bytes(v.data(), v.size() * sizeof(T));
    }
    uint64_t digest() const {
        uint64_t z = m_h + 0x9E3779B97F4A7C15ull;
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }

private:
    void mix(uint64_t w) {
        m_h ^= w * 0x87C37B91114253D5ull;
        m_h = ((m_h << 31) | (m_h >> 33)) * 0x4CF5AD432745937Full + 0x52DCE729u;
    }
    uint64_t m_h = 0x243F6A8885A308D3ull;
};

struct FileHeader {
    char magic[8];
    uint32_t version;
    uint32_t headerBytes;
    uint64_t key;
    uint64_t objectCount;
    uint64_t vertexLightCount;
    int32_t probeDims[3];
    uint32_t reserved;
    float probeBounds[6];
    uint64_t payloadBytes;
    uint64_t payloadHash;
};
static_assert(sizeof(FileHeader) == 96, "the header has no padding: it is written as raw bytes");

// The payload: per object its vertex count and vec4s, then per object SH and sun visibility,
// then the probes' SH and sun visibility. Native (little-endian) floats.
std::vector<char> serializePayload(const Scene& scene) {
    std::vector<char> out;
    const auto put = [&](const void* p, size_t n) { out.insert(out.end(), static_cast<const char*>(p), static_cast<const char*>(p) + n); };
    for (const Object& o : scene.objects) {
        const uint64_t n = o.bakedVertexLight.size();
        put(&n, sizeof n);
        if (n) put(o.bakedVertexLight.data(), n * sizeof(glm::vec4));
    }
    for (const Object& o : scene.objects) put(o.sh.data(), sizeof(SH9)), put(&o.sunVisibility, sizeof(float));
    if (!scene.probes.sh.empty()) put(scene.probes.sh.data(), scene.probes.sh.size() * sizeof(SH9));
    if (!scene.probes.sunVisibility.empty()) put(scene.probes.sunVisibility.data(), scene.probes.sunVisibility.size() * sizeof(float));
    return out;
}

uint64_t hashBytes(const std::vector<char>& v) {
    Hasher h;
    h.array(v);
    return h.digest();
}

std::string cachePath(const std::string& dir, uint64_t key) {
    char name[64];
    std::snprintf(name, sizeof name, "bake-%016llx.bin", static_cast<unsigned long long>(key));
    return (std::filesystem::path(dir) / name).string();
}

size_t expectedVertexLights(const Scene& scene, const Object& o) {
    return o.dynamic ? 0 : scene.meshes[static_cast<size_t>(o.mesh)].positions.size();
}

// Loads a cache file into `scene` only if every check passes; otherwise leaves it untouched.
bool loadCache(const std::string& path, uint64_t key, Scene& scene) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return false;
    std::vector<char> file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    FileHeader h;
    if (file.size() < sizeof h) return false;
    std::memcpy(&h, file.data(), sizeof h);
    if (std::memcmp(h.magic, kMagic, sizeof kMagic) != 0 || h.version != kBakeVersion || h.headerBytes != sizeof h ||
        h.key != key || h.objectCount != scene.objects.size() || h.payloadBytes != file.size() - sizeof h)
        return false;
    const std::vector<char> payload(file.begin() + static_cast<std::ptrdiff_t>(sizeof h), file.end());
    if (hashBytes(payload) != h.payloadHash) return false;
    for (int a = 0; a < 3; ++a)
        if (h.probeDims[a] < 0 || h.probeDims[a] > kMaxProbesPerAxis) return false;
    const size_t probes = static_cast<size_t>(h.probeDims[0]) * static_cast<size_t>(h.probeDims[1]) * static_cast<size_t>(h.probeDims[2]);

    size_t at = 0;
    const auto get = [&](void* dst, size_t n) {
        if (n > payload.size() - at) return false;
        std::memcpy(dst, payload.data() + at, n);
        at += n;
        return true;
    };
    std::vector<std::vector<glm::vec4>> lights(scene.objects.size());
    for (size_t i = 0; i < scene.objects.size(); ++i) {
        uint64_t n = 0;
        if (!get(&n, sizeof n) || n != expectedVertexLights(scene, scene.objects[i])) return false;
        lights[i].resize(static_cast<size_t>(n));
        if (n && !get(lights[i].data(), static_cast<size_t>(n) * sizeof(glm::vec4))) return false;
    }
    std::vector<SH9> objectSh(scene.objects.size());
    std::vector<float> objectSun(scene.objects.size());
    for (size_t i = 0; i < scene.objects.size(); ++i)
        if (!get(objectSh[i].data(), sizeof(SH9)) || !get(&objectSun[i], sizeof(float))) return false;
    ProbeGrid grid;
    grid.dims = {h.probeDims[0], h.probeDims[1], h.probeDims[2]};
    grid.bounds.min = {h.probeBounds[0], h.probeBounds[1], h.probeBounds[2]};
    grid.bounds.max = {h.probeBounds[3], h.probeBounds[4], h.probeBounds[5]};
    grid.sh.resize(probes);
    grid.sunVisibility.resize(probes);
    if (probes && (!get(grid.sh.data(), probes * sizeof(SH9)) || !get(grid.sunVisibility.data(), probes * sizeof(float)))) return false;
    if (at != payload.size()) return false;

    for (size_t i = 0; i < scene.objects.size(); ++i) {
        Object& o = scene.objects[i];
        o.bakedVertexLight = std::move(lights[i]);
        o.sh = objectSh[i];
        o.sunVisibility = objectSun[i];
    }
    scene.probes = std::move(grid);
    return true;
}

bool writeCache(const std::string& path, uint64_t key, const Scene& scene) {
    FileHeader h{};
    std::memcpy(h.magic, kMagic, sizeof kMagic);
    h.version = kBakeVersion;
    h.headerBytes = sizeof h;
    h.key = key;
    h.objectCount = scene.objects.size();
    for (const Object& o : scene.objects) h.vertexLightCount += o.bakedVertexLight.size();
    for (int a = 0; a < 3; ++a) {
        h.probeDims[a] = scene.probes.dims[a];
        h.probeBounds[a] = scene.probes.bounds.min[a];
        h.probeBounds[3 + a] = scene.probes.bounds.max[a];
    }
    const std::vector<char> payload = serializePayload(scene);
    h.payloadBytes = payload.size();
    h.payloadHash = hashBytes(payload);

    std::error_code ec;
    std::filesystem::create_directories(std::filesystem::path(path).parent_path(), ec);
    // A name no other process or thread writes, so concurrent bakes of one scene never interleave;
    // rename() then publishes a complete file atomically.
    const std::string temp = path + ".tmp." + std::to_string(::getpid()) + "." +
                             std::to_string(std::hash<std::thread::id>{}(std::this_thread::get_id()));
    {
        std::ofstream out(temp, std::ios::binary | std::ios::trunc);
        out.write(reinterpret_cast<const char*>(&h), sizeof h);
        out.write(payload.data(), static_cast<std::streamsize>(payload.size()));
        out.close();
        if (!out) {
            std::filesystem::remove(temp, ec);
            return false;
        }
    }
    std::filesystem::rename(temp, path, ec);
    if (ec) std::filesystem::remove(temp, ec);
    return !ec;
}

}  // namespace

uint64_t bakeKey(const Scene& scene, const BakeOptions& o) {
    Hasher h;
    h.value(kBakeVersion);
    h.value(o.sunMapSize), h.value(o.skyMapSize), h.value(o.skyDirections), h.value(o.sunPcfRadius), h.value(o.probeSpacing);
    h.value(scene.sun.direction), h.value(scene.sun.color), h.value(scene.sun.intensity), h.value(scene.skyColor), h.value(scene.groundColor);
    h.value(static_cast<uint64_t>(scene.objects.size()));
    for (const Object& obj : scene.objects) {
        h.value(obj.mesh), h.value(obj.world), h.value(obj.dynamic), h.value(obj.castsShadows), h.value(obj.sunBaked);
        if (obj.dynamic) {  // its frame-0 position
            const Motion& m = obj.motion;
            h.value(m.amplitude), h.value(m.frequency), h.value(m.phase), h.value(m.spinAxis), h.value(m.spin);
        }
    }
    h.value(static_cast<uint64_t>(scene.meshes.size()));
    for (const Mesh& m : scene.meshes) {
        h.array(m.positions), h.array(m.normals), h.array(m.indices), h.value(m.material);
        const bool masked = m.material >= 0 && static_cast<size_t>(m.material) < scene.materials.size() &&
                            scene.materials[static_cast<size_t>(m.material)].alphaMask;
        h.value(masked);
    }
    return h.digest();
}

BakeStats bake(Scene& scene, const BakeOptions& options) {
    const auto start = std::chrono::steady_clock::now();
    BakeStats stats;
    for (const Object& o : scene.objects) {
        CHECK(o.mesh >= 0 && static_cast<size_t>(o.mesh) < scene.meshes.size());
        if (o.dynamic) ++stats.dynamicObjects;
        else ++stats.staticObjects, stats.verticesBaked += scene.meshes[static_cast<size_t>(o.mesh)].positions.size();
    }
    const auto finish = [&]() {
        stats.probes = scene.probes.sh.size();
        stats.milliseconds = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
        return stats;
    };
    stats.key = bakeKey(scene, options);
    if (!options.cacheDir.empty()) {
        stats.cacheFile = cachePath(options.cacheDir, stats.key);
        if (loadCache(stats.cacheFile, stats.key, scene)) {
            stats.cacheHit = true;
            return finish();
        }
    }

    const unsigned threads = options.threads ? options.threads : std::max(1u, std::thread::hardware_concurrency());
    const StaticGeometry geometry = gatherStatic(scene);
    Bounds bounds = scene.worldBounds();
    if (bounds.empty()) bounds.extend(glm::vec3(-1.0f)), bounds.extend(glm::vec3(1.0f));

    DepthMap sunMap(scene.sun.direction, bounds, std::max(options.sunMapSize, 16u));
    renderMap(sunMap, geometry, threads, static_cast<int>(2 * threads));
    Baker baker{scene, options, {}, &sunMap};
    for (const glm::vec3& d : hemisphereDirections(std::max(options.skyDirections, 1u)))
        baker.sky.emplace_back(d, bounds, std::max(options.skyMapSize, 16u));
    parallelFor(baker.sky.size(), threads, 1, [&](size_t begin, size_t end) {
        for (size_t i = begin; i < end; ++i) renderMap(baker.sky[i], geometry, 1, 1);
    });

    // Per static vertex: each one independent, so the split over threads cannot change a bit.
    std::vector<glm::vec4> light(geometry.positions.size());
    parallelFor(light.size(), threads, 1024, [&](size_t begin, size_t end) {
        for (size_t v = begin; v < end; ++v) {
            const glm::vec3& p = geometry.positions[v];
            const glm::vec3& n = geometry.normals[v];
            light[v] = glm::vec4(baker.irradiance(p, n), baker.sunVisibility(p, n));
        }
    });
    for (size_t i = 0; i < scene.objects.size(); ++i) {
        Object& o = scene.objects[i];
        o.bakedVertexLight.clear();
        if (o.dynamic) continue;
        o.sh = SH9{}, o.sunVisibility = 1.0f;  // the SH terms are the dynamic objects'
        const size_t first = geometry.firstVertex[i], n = scene.meshes[static_cast<size_t>(o.mesh)].positions.size();
        o.bakedVertexLight.assign(light.begin() + static_cast<std::ptrdiff_t>(first), light.begin() + static_cast<std::ptrdiff_t>(first + n));
        if (!o.sunBaked) continue;
        // The sun in the light map: its diffuse light at the baked visibility, as irradiance (the
        // G-buffer divides by π; the real-time sun adds radiance · N·L · albedo); no sun
        // occlusion left for the real-time sun.
        const glm::vec3 radiance = scene.sun.color * scene.sun.intensity * 3.14159265f;
        for (size_t v = 0; v < n; ++v) {
            glm::vec4& l = o.bakedVertexLight[v];
            const float ndotl = std::max(0.0f, glm::dot(geometry.normals[first + v], scene.sun.direction));
            l = glm::vec4(glm::vec3(l) + radiance * (l.w * ndotl), 0.0f);
        }
    }

    scene.probes = probeLayout(bounds, options.probeSpacing);
    parallelFor(scene.probes.sh.size(), threads, 64, [&](size_t begin, size_t end) {
        for (size_t i = begin; i < end; ++i) baker.probe(probePosition(scene.probes, i), scene.probes.sh[i], scene.probes.sunVisibility[i]);
    });
    // Dynamic objects: the probes where they are at frame 0 (the renderer re-samples every frame).
    for (size_t i = 0; i < scene.objects.size(); ++i) {
        Object& o = scene.objects[i];
        if (o.dynamic) o.sh = scene.probeLight(i, scene.objectWorld(i, 0.0), &o.sunVisibility);
    }

    if (!options.cacheDir.empty()) stats.cacheWritten = writeCache(stats.cacheFile, stats.key, scene);
    return finish();
}

}  // namespace cf::render
