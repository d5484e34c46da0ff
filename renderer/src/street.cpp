// builtin:street — the generated level (docs/STREET.md).
//
// Layout, in metres: the street runs along −Z from z = +12 to z = −138. The road is |x| < 6 with a
// camber and shell craters, pavements reach the facades at |x| = 9.5, buildings are 12 m deep on
// both sides (an alley cuts the right side at z ∈ [−62, −56]) and a building closes the far end.
// Static geometry is modelled in world space and grouped into meshes by material and by a 24 m
// stretch of street per side, so per-mesh culling works; repeated props (crates, barrels,
// sandbag walls, lamp posts, vehicles) are instances of shared meshes.
#include "renderer/street.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <tuple>

#include <glm/gtc/matrix_transform.hpp>

#include "street_mesh.h"
#include "street_textures.h"

namespace cf::render {
namespace {

using street::detCos;
using street::detSin;
using street::hashInts;
using street::kPi;
using street::MeshBuilder;
using street::Rng;
using street::rotationX;
using street::rotationY;
using street::rotationZ;
using street::translation;

constexpr float kRoadHalf = 6.0f;
constexpr float kFacade = 9.5f;
constexpr float kKerb = 0.15f;  // pavement height above the road's edge
constexpr float kStreetNear = 12.0f, kStreetFar = -138.0f;
constexpr float kBuildingDepth = 12.0f;
constexpr float kChunk = 24.0f;  // length of street one static mesh covers
constexpr float kAlleyNear = -56.0f, kAlleyFar = -62.0f, kAlleyEnd = kFacade + kBuildingDepth + 8.0f;
constexpr float kFloor = 3.2f;
constexpr float kFacadeCell = 0.5f;  // grid spacing of walls at detail 1 (the bake is per vertex)

struct Materials {
    int asphalt, pavement, concrete, brick, plaster, rust, paint, wood, cloth, glass, windowLit, interior, lampGlow,
        fireGlow, fence, banner, rubble;
};

struct Crater {
    glm::vec2 centre;  // x, z
    float radius, depth;
};

// A window, door or shop front cut into a facade, in facade-local coordinates.
struct Opening {
    enum class Fill { kGlass, kLit, kDoor, kDark };
    float s0, s1, t0, t1;
    float depth;
    Fill fill;
    bool sill;
};

// One building: its facade frame maps facade-local (s along the facade to the right as seen from
// the street, t up, d towards the street) to world.
struct Building {
    glm::mat4 frame;
    int side;  // −1 left, +1 right, 0 across the far end
    float length;
    int floors;
    float groundHeight;
    int wall;
    float wallUv;  // metres per texture repeat of the wall material
    bool arcade, damaged, balconies;
    float height() const { return groundHeight + static_cast<float>(floors - 1) * kFloor; }
    glm::vec3 world(float s, float t, float d) const { return glm::vec3(frame * glm::vec4(s, t, d, 1.0f)); }
    glm::vec3 normal() const { return glm::vec3(frame[2]); }
};

glm::mat4 facadeFrame(const glm::vec3& origin, const glm::vec3& normal) {
    const glm::vec3 up(0.0f, 1.0f, 0.0f);
    glm::mat4 m(1.0f);
    m[0] = glm::vec4(glm::cross(up, normal), 0.0f);
    m[1] = glm::vec4(up, 0.0f);
    m[2] = glm::vec4(normal, 0.0f);
    m[3] = glm::vec4(origin, 1.0f);
    return m;
}

glm::mat4 scaling(float s) { return glm::mat4(glm::vec4(s, 0, 0, 0), glm::vec4(0, s, 0, 0), glm::vec4(0, 0, s, 0), glm::vec4(0, 0, 0, 1)); }

class StreetGenerator {
public:
    explicit StreetGenerator(const StreetOptions& o)
        : m_detail(std::clamp(o.detail, 0.1f, 4.0f)), m_seed(o.seed), m_textureSize(std::max(o.textureSize, 32u)) {
        m_scene.source = "builtin:street";
    }

    Scene build() {
        materials();
        environment();
        craters();
        ground();
        buildings();
        alley();
        rubble();
        props();
        dynamics();
        flushChunks();
        lights();
        cameras();
        return std::move(m_scene);
    }

private:
    // Independent random streams, so changing the detail (which changes how many numbers the
    // scatter draws) never moves a building.
    Rng stream(uint64_t id) const { return Rng(hashInts(m_seed, id)); }
    float cell(float base) const { return base / m_detail; }
    int segments(float base) const { return std::max(3, static_cast<int>(std::lround(base * m_detail))); }
    int cells(float length, float size) const { return std::max(1, static_cast<int>(std::ceil(length / size - 1e-3f))); }

    void materials();
    void environment();
    void craters();
    float roadHeight(float x, float z) const;
    float groundY(float x, float z) const { return std::abs(x) < kRoadHalf ? roadHeight(x, z) : kKerb; }
    void ground();
    void buildings();
    void building(const Building& b, Rng& rng);
    void wallCell(const Building& b, float s0, float s1, float t0, float t1, float d, const Opening* o);
    void opening(const Building& b, const Opening& o, float d);
    void arcade(const Building& b, Rng& rng);
    void balcony(const Building& b, float centre, float base);
    void brokenWall(MeshBuilder& m, float s0, float s1, float base, float d, float thickness, uint64_t seed, float maxHeight,
                    float uvScale);
    void alley();
    void rubblePile(const glm::vec3& centre, float radius, int material, uint64_t seed);
    void rubble();
    void props();
    void dynamics();
    void lights();
    void cameras();

    // The static mesh for `material` on `side` in the stretch of street around z, with its
    // transform set to `frame` (so callers model in their own frame).
    MeshBuilder& chunk(int material, int side, float z, const glm::mat4& frame) {
        const int index = std::clamp(static_cast<int>((kStreetNear - z) / kChunk), 0, 64);
        auto [it, inserted] = m_chunks.try_emplace({material, side, index});
        if (inserted) {
            static constexpr const char* kSide[] = {"L", "C", "R"};
            it->second = MeshBuilder(m_scene.materials[static_cast<size_t>(material)].name + "." + kSide[side + 1] + "." +
                                         std::to_string(index),
                                     material);
        }
        it->second.setTransform(frame);
        return it->second;
    }
    void flushChunks() {
        for (auto& [key, builder] : m_chunks) {
            if (builder.empty()) continue;
            const int mesh = addMesh(builder.finish());
            Object& o = addObject(m_scene.meshes[static_cast<size_t>(mesh)].name, mesh, glm::mat4(1.0f));
            o.minScreenSize = o.minShadowMapSize = 0.0005f;  // buildings cast at any size
        }
        m_chunks.clear();
    }
    int addMesh(Mesh m) {
        m_scene.meshes.push_back(std::move(m));
        return static_cast<int>(m_scene.meshes.size() - 1);
    }
    Object& addObject(std::string name, int mesh, const glm::mat4& world) {
        Object o;
        o.name = std::move(name);
        o.mesh = mesh;
        o.world = world;
        m_scene.objects.push_back(std::move(o));
        return m_scene.objects.back();
    }
    int addMaterial(Material m) {
        m_scene.materials.push_back(std::move(m));
        return static_cast<int>(m_scene.materials.size() - 1);
    }
    Light& addLight(std::string name, LightType type, const glm::vec3& position, const glm::vec3& color, float intensity,
                    float range) {
        Light l;
        l.name = std::move(name);
        l.type = type;
        l.position = position;
        l.color = color;
        l.intensity = intensity;
        l.range = range;
        m_scene.lights.push_back(std::move(l));
        return m_scene.lights.back();
    }

    float m_detail;
    uint64_t m_seed;
    uint32_t m_textureSize;
    Scene m_scene;
    Materials m_mat{};
    std::map<std::tuple<int, int, int>, MeshBuilder> m_chunks;  // ordered: deterministic mesh order
    std::vector<Crater> m_craters;
    std::vector<glm::vec3> m_litWindows;  // world points just outside lit windows
    std::vector<glm::vec3> m_arcadeBulbs;
    std::vector<glm::vec4> m_rubbleSites;  // xyz centre, w radius
    std::vector<glm::vec3> m_fires;          // light positions
    std::vector<glm::vec3> m_burningRubble;  // on rubble piles (props() adds the flames)
    glm::vec3 m_alleyBarrel{0.0f};           // a burning barrel by the alley's door
    std::vector<glm::mat4> m_lamps;          // lamp post transforms
    int m_apcMesh = -1;
    std::vector<glm::vec3> m_sparks;
    std::vector<std::pair<glm::vec3, glm::vec3>> m_searchlights;  // position, target
    std::vector<glm::mat4> m_parkedVehicles;
    std::vector<std::pair<glm::vec3, glm::vec3>> m_muzzles;  // position, direction
};

void StreetGenerator::materials() {
    const street::StreetTextures t = street::addStreetTextures(m_scene.textures, m_seed, m_textureSize);
    const auto make = [&](const char* name, int albedo, int normal, float power, float intensity) {
        Material m;
        m.name = name;
        m.albedoTexture = albedo;
        m.normalTexture = normal;
        m.specPower = power;
        m.specIntensity = intensity;
        return m;
    };
    m_mat.asphalt = addMaterial(make("asphalt", t.asphalt, t.asphaltNormal, 16, 0.15f));
    m_mat.pavement = addMaterial(make("pavement", t.pavement, t.pavementNormal, 24, 0.2f));
    m_mat.concrete = addMaterial(make("concrete", t.concrete, -1, 16, 0.15f));
    m_mat.brick = addMaterial(make("brick", t.brick, t.brickNormal, 12, 0.1f));
    m_mat.plaster = addMaterial(make("plaster", t.plaster, t.plasterNormal, 10, 0.1f));
    m_mat.rust = addMaterial(make("rusted_metal", t.rust, -1, 40, 0.35f));
    m_mat.paint = addMaterial(make("painted_metal", t.paint, -1, 64, 0.5f));
    m_mat.wood = addMaterial(make("wood", t.wood, -1, 12, 0.12f));
    m_mat.cloth = addMaterial(make("sandbag", t.cloth, t.clothNormal, 6, 0.05f));
    m_mat.glass = addMaterial(make("window_glass", t.glass, -1, 256, 0.9f));
    Material lit = make("window_lit", t.windowLit, -1, 64, 0.4f);
    lit.emissive = {1.2f, 0.8f, 0.4f};
    m_mat.windowLit = addMaterial(lit);
    Material interior = make("interior", -1, -1, 4, 0.0f);
    interior.albedo = glm::vec3(0.06f);
    m_mat.interior = addMaterial(interior);
    Material glow = make("lamp_glow", -1, -1, 8, 0.0f);
    glow.emissive = {6.0f, 4.2f, 2.0f};
    m_mat.lampGlow = addMaterial(glow);
    Material fire = make("fire_glow", -1, -1, 4, 0.0f);
    fire.albedo = {1.0f, 0.6f, 0.3f};
    fire.emissive = {8.0f, 3.0f, 0.8f};
    m_mat.fireGlow = addMaterial(fire);
    Material fence = make("chain_link", t.fence, -1, 48, 0.4f);
    fence.alphaMask = true;
    fence.doubleSided = true;
    m_mat.fence = addMaterial(fence);
    Material banner = make("banner", t.banner, -1, 8, 0.05f);
    banner.alphaMask = true;
    banner.doubleSided = true;
    m_mat.banner = addMaterial(banner);
    Material rubble = make("rubble", t.concrete, t.plasterNormal, 12, 0.1f);
    rubble.albedo = {0.85f, 0.8f, 0.74f};
    m_mat.rubble = addMaterial(rubble);
}

void StreetGenerator::environment() {
    // A low evening sun (32° up) over the far left buildings: their facades throw long shadows
    // diagonally across the street, the right facades catch the light on their upper floors.
    m_scene.sun.direction = glm::normalize(glm::vec3(-0.38f, 0.53f, -0.76f));
    m_scene.sun.color = {1.0f, 0.62f, 0.36f};
    m_scene.sun.intensity = 3.5f;
    m_scene.skyColor = {0.40f, 0.34f, 0.29f};  // Helghan haze
    m_scene.groundColor = {0.11f, 0.09f, 0.07f};
    m_scene.ambient = glm::vec3(0.02f, 0.018f, 0.016f);
}

void StreetGenerator::craters() {
    Rng rng = stream(1);
    for (int i = 0; i < 7; ++i) {
        const float z = kStreetNear - 14.0f - static_cast<float>(i) * 19.0f + rng.range(-5.0f, 5.0f);
        m_craters.push_back({{rng.range(-3.5f, 3.5f), z}, rng.range(1.2f, 2.3f), rng.range(0.25f, 0.55f)});
    }
}

float StreetGenerator::roadHeight(float x, float z) const {
    const float across = x / kRoadHalf;
    float h = 0.06f * (1.0f - across * across);  // camber, 0 at the kerb
    for (const Crater& c : m_craters) {
        const float dx = x - c.centre.x, dz = z - c.centre.y;
        const float t2 = (dx * dx + dz * dz) / (c.radius * c.radius);
        if (t2 >= 2.25f) continue;
        if (t2 < 1.0f) h -= c.depth * (1.0f - t2) * (1.0f - t2);
        const float rim = (std::sqrt(t2) - 1.1f) / 0.4f;  // a raised lip of thrown-up asphalt
        if (rim * rim < 1.0f) h += 0.3f * c.depth * (1.0f - rim * rim);
    }
    return h;
}

void StreetGenerator::ground() {
    const float roadCell = cell(0.4f), paveCell = cell(0.6f);
    const auto road = [this](float x, float z) { return roadHeight(x, z); };
    const auto flat = [](float, float) { return kKerb; };
    for (float zHi = kStreetNear; zHi > kStreetFar + 1e-3f; zHi -= kChunk) {
        const float zLo = std::max(zHi - kChunk, kStreetFar), len = zHi - zLo, mid = (zHi + zLo) * 0.5f;
        chunk(m_mat.asphalt, 0, mid, glm::mat4(1.0f))
            .heightGrid(-kRoadHalf, zHi, kRoadHalf, zLo, cells(2 * kRoadHalf, roadCell), cells(len, roadCell), road, 4.0f);
        for (int side = -1; side <= 1; side += 2) {
            const float s = static_cast<float>(side);
            chunk(m_mat.pavement, side, mid, glm::mat4(1.0f))
                .heightGrid(s * kRoadHalf, zHi, s * kFacade, zLo, cells(kFacade - kRoadHalf, paveCell), cells(len, paveCell),
                            flat, 2.4f);
            chunk(m_mat.concrete, side, mid, glm::mat4(1.0f))
                .grid({s * kRoadHalf, kKerb, zHi}, {0, 0, zLo - zHi}, {0, -kKerb, 0}, {-s, 0, 0}, cells(len, paveCell), 1,
                      {0, 0}, {len / 2.0f, 0}, {0, kKerb / 2.0f});
        }
    }
}

void StreetGenerator::buildings() {
    Rng rng = stream(2);
    const int walls[] = {m_mat.brick, m_mat.brick, m_mat.plaster, m_mat.plaster, m_mat.concrete};
    const auto make = [&](const glm::mat4& frame, int side, float length) {
        Building b;
        b.frame = frame;
        b.side = side;
        b.length = length;
        b.floors = rng.between(3, 6);
        b.wall = walls[rng.between(0, 4)];
        b.wallUv = b.wall == m_mat.plaster ? 3.0f : 2.0f;
        b.damaged = rng.chance(0.25f);
        b.arcade = !b.damaged && rng.chance(0.35f);
        b.balconies = rng.chance(0.45f);
        b.groundHeight = b.arcade ? 4.6f : 3.8f;
        return b;
    };
    for (int side = -1; side <= 1; side += 2) {
        float z = kStreetNear;
        while (z > kStreetFar + 1e-3f) {
            float zEnd = z - rng.range(10.0f, 18.0f);
            if (zEnd < kStreetFar + 6.0f) zEnd = kStreetFar;  // no sliver at the end
            bool beforeAlley = false;
            if (side > 0 && z > kAlleyFar && zEnd < kAlleyNear) {
                if (z - kAlleyNear < 5.0f) {  // too short a gap before the alley: a courtyard
                    z = kAlleyFar;
                    continue;
                }
                zEnd = kAlleyNear, beforeAlley = true;
            }
            // Left facades face +x and run towards −z; right facades face −x and run towards +z.
            const glm::mat4 frame = side < 0 ? facadeFrame({-kFacade, 0, z}, {1, 0, 0}) : facadeFrame({kFacade, 0, zEnd}, {-1, 0, 0});
            building(make(frame, side, z - zEnd), rng);
            z = beforeAlley ? kAlleyFar : zEnd;
        }
    }
    Building end = make(facadeFrame({-kFacade, 0, kStreetFar}, {0, 0, 1}), 0, 2.0f * kFacade);
    end.floors = 6, end.damaged = false, end.arcade = true, end.groundHeight = 4.6f;
    building(end, rng);
}

void StreetGenerator::building(const Building& b, Rng& rng) {
    const float z = b.world(b.length * 0.5f, 0, 0).z;
    const float H = b.height();
    const int bays = std::max(2, static_cast<int>(std::lround(b.length / 3.2f)));
    const float bayW = b.length / static_cast<float>(bays);
    const auto base = [&](int f) { return f == 0 ? 0.0f : b.groundHeight + static_cast<float>(f - 1) * kFloor; };
    const auto top = [&](int f) { return b.groundHeight + static_cast<float>(f) * kFloor; };
    using Fill = Opening::Fill;

    for (int f = 0; f < b.floors; ++f) {
        if (f == 0 && b.arcade) {
            arcade(b, rng);
            continue;
        }
        for (int k = 0; k < bays; ++k) {
            const float s0 = bayW * static_cast<float>(k), s1 = s0 + bayW, mid = (s0 + s1) * 0.5f;
            Opening o{};
            const float r = rng.unit();
            if (f == 0) {
                if (r < 0.35f) o = {mid - 0.55f, mid + 0.55f, kKerb, 2.4f, 0.3f, Fill::kDoor, false};
                else if (r < 0.85f)
                    o = {s0 + 0.45f, s1 - 0.45f, 0.7f, 2.6f, 0.3f,
                         b.damaged ? Fill::kDoor : (rng.chance(0.3f) ? Fill::kLit : Fill::kGlass), true};
                else {
                    wallCell(b, s0, s1, base(f), top(f), 0.0f, nullptr);
                    continue;
                }
            } else if (b.balconies && (k & 1) && rng.chance(0.6f)) {
                o = {mid - 0.55f, mid + 0.55f, base(f) + 0.05f, base(f) + 2.4f, 0.25f, rng.chance(0.2f) ? Fill::kLit : Fill::kGlass,
                     false};
                balcony(b, mid, base(f));
            } else {
                const float w = std::min(1.4f, bayW - 1.0f) * 0.5f;
                const Fill fill = b.damaged ? (rng.chance(0.5f) ? Fill::kDark : Fill::kGlass)
                                            : (rng.chance(0.18f) ? Fill::kLit : Fill::kGlass);
                o = {mid - w, mid + w, base(f) + 0.9f, base(f) + 2.6f, 0.25f, fill, true};
            }
            wallCell(b, s0, s1, base(f), top(f), 0.0f, &o);
            opening(b, o, 0.0f);
        }
    }

    // String courses at the floor lines, the cornice, the roof, party walls and the back.
    MeshBuilder& trim = chunk(m_mat.concrete, b.side, z, b.frame);
    for (int f = 1; f < b.floors; ++f) trim.box({0, base(f) - 0.12f, 0}, {b.length, base(f), 0.06f}, 2.0f, cell(1.0f));
    MeshBuilder& wall = chunk(b.wall, b.side, z, b.frame);
    if (b.damaged) {
        brokenWall(wall, 0, b.length, H, 0.0f, 0.3f, rng.next(), 2.5f, b.wallUv);
        m_rubbleSites.emplace_back(b.world(b.length * rng.range(0.3f, 0.7f), 0, 1.6f), rng.range(2.0f, 3.0f));
    } else {
        chunk(m_mat.concrete, b.side, z, b.frame).box({-0.05f, H, -0.1f}, {b.length + 0.05f, H + 0.35f, 0.3f}, 2.0f, cell(1.0f));
    }
    MeshBuilder& roof = chunk(m_mat.concrete, b.side, z, b.frame);
    roof.grid({0, H, 0}, {b.length, 0, 0}, {0, 0, -kBuildingDepth}, {0, 1, 0}, cells(b.length, cell(2.0f)),
              cells(kBuildingDepth, cell(2.0f)), {0, 0}, {b.length / 2.0f, 0}, {0, kBuildingDepth / 2.0f});
    MeshBuilder& sides = chunk(b.wall, b.side, z, b.frame);
    const float sideCell = cell(1.0f);
    sides.grid({0, H, 0}, {0, 0, -kBuildingDepth}, {0, -H, 0}, {-1, 0, 0}, cells(kBuildingDepth, sideCell), cells(H, sideCell),
               {0, 0}, {kBuildingDepth / b.wallUv, 0}, {0, H / b.wallUv});
    sides.grid({b.length, H, -kBuildingDepth}, {0, 0, kBuildingDepth}, {0, -H, 0}, {1, 0, 0}, cells(kBuildingDepth, sideCell),
               cells(H, sideCell), {0, 0}, {kBuildingDepth / b.wallUv, 0}, {0, H / b.wallUv});
    sides.grid({b.length, H, -kBuildingDepth}, {-b.length, 0, 0}, {0, -H, 0}, {0, 0, -1}, cells(b.length, cell(2.0f)),
               cells(H, cell(2.0f)), {0, 0}, {b.length / b.wallUv, 0}, {0, H / b.wallUv});

    // Searchlights on a few roofs, aimed down into the street.
    if (!b.damaged && b.side != 0 && rng.chance(0.3f) && m_searchlights.size() < 4) {
        const glm::vec3 p = b.world(b.length * 0.5f, H + 1.2f, -0.5f);
        m_searchlights.emplace_back(p, glm::vec3(rng.range(-3.0f, 3.0f), 0.0f, p.z - rng.range(4.0f, 12.0f)));
        chunk(m_mat.rust, b.side, z, translation(p)).cylinder({0, -1.2f, 0}, 0.25f, 1.0f, segments(12), 1, 1.0f, true);
    }
    // A torn banner hanging from the cornice of some left-hand and far-end buildings.
    if (b.side <= 0 && !b.damaged && rng.chance(0.5f)) {
        const float s = b.length * rng.range(0.3f, 0.7f);
        chunk(m_mat.banner, b.side, z, b.frame)
            .grid({s - 1.2f, H - 0.4f, 0.12f}, {2.4f, 0, 0}, {0, -5.0f, 0}, {0, 0, 1}, cells(2.4f, cell(0.6f)),
                  cells(5.0f, cell(0.6f)), {0, 0}, {1, 0}, {0, 1});
    }
    // Sparking cables on some damaged facades.
    if (b.damaged) m_sparks.push_back(b.world(b.length * rng.range(0.2f, 0.8f), rng.range(3.0f, H - 1.0f), 0.4f));
}

void StreetGenerator::wallCell(const Building& b, float s0, float s1, float t0, float t1, float d, const Opening* o) {
    MeshBuilder& m = chunk(b.wall, b.side, b.world(b.length * 0.5f, 0, 0).z, b.frame);
    const float c = cell(kFacadeCell), k = 1.0f / b.wallUv;
    const auto rect = [&](float a0, float a1, float h0, float h1) {
        if (a1 - a0 < 1e-3f || h1 - h0 < 1e-3f) return;
        m.grid({a0, h1, d}, {a1 - a0, 0, 0}, {0, h0 - h1, 0}, {0, 0, 1}, cells(a1 - a0, c), cells(h1 - h0, c), {a0 * k, -h1 * k},
               {(a1 - a0) * k, 0}, {0, (h1 - h0) * k});
    };
    if (!o) return rect(s0, s1, t0, t1);
    rect(s0, o->s0, t0, t1);
    rect(o->s1, s1, t0, t1);
    rect(o->s0, o->s1, t0, o->t0);
    rect(o->s0, o->s1, o->t1, t1);
}

void StreetGenerator::opening(const Building& b, const Opening& o, float d) {
    using Fill = Opening::Fill;
    const float z = b.world(b.length * 0.5f, 0, 0).z;
    const float w = o.s1 - o.s0, h = o.t1 - o.t0, back = d - o.depth;
    const float c = cell(kFacadeCell), k = 1.0f / b.wallUv;
    MeshBuilder& wall = chunk(b.wall, b.side, z, b.frame);
    // The reveals: the wall's thickness around the opening.
    wall.grid({o.s0, o.t1, d}, {0, 0, -o.depth}, {0, -h, 0}, {1, 0, 0}, 1, cells(h, c), {0, 0}, {o.depth * k, 0}, {0, h * k});
    wall.grid({o.s1, o.t1, back}, {0, 0, o.depth}, {0, -h, 0}, {-1, 0, 0}, 1, cells(h, c), {0, 0}, {o.depth * k, 0}, {0, h * k});
    wall.grid({o.s0, o.t0, d}, {w, 0, 0}, {0, 0, -o.depth}, {0, 1, 0}, cells(w, c), 1, {0, 0}, {w * k, 0}, {0, o.depth * k});
    wall.grid({o.s0, o.t1, back}, {w, 0, 0}, {0, 0, o.depth}, {0, -1, 0}, cells(w, c), 1, {0, 0}, {w * k, 0}, {0, o.depth * k});
    const int fillMaterial = o.fill == Fill::kLit    ? m_mat.windowLit
                             : o.fill == Fill::kDoor ? m_mat.wood
                             : o.fill == Fill::kDark ? m_mat.interior
                                                     : m_mat.glass;
    chunk(fillMaterial, b.side, z, b.frame)
        .grid({o.s0, o.t1, back}, {w, 0, 0}, {0, -h, 0}, {0, 0, 1}, cells(w, c), cells(h, c), {0, 0}, {1, 0}, {0, 1});
    if (o.fill == Fill::kLit) m_litWindows.push_back(b.world((o.s0 + o.s1) * 0.5f, (o.t0 + o.t1) * 0.5f, d + 0.7f));
    if (o.fill == Fill::kGlass || o.fill == Fill::kLit) {
        // A recessed frame with a mullion and a transom, just proud of the glass.
        MeshBuilder& frame = chunk(b.wall == m_mat.brick ? m_mat.wood : m_mat.rust, b.side, z, b.frame);
        const float ft = 0.06f, dA = back + 0.01f, dB = back + 0.07f, sm = (o.s0 + o.s1) * 0.5f, tt = o.t0 + 0.65f * h;
        frame.box({o.s0, o.t0, dA}, {o.s0 + ft, o.t1, dB}, 1.0f, 10.0f);
        frame.box({o.s1 - ft, o.t0, dA}, {o.s1, o.t1, dB}, 1.0f, 10.0f);
        frame.box({o.s0 + ft, o.t0, dA}, {o.s1 - ft, o.t0 + ft, dB}, 1.0f, 10.0f);
        frame.box({o.s0 + ft, o.t1 - ft, dA}, {o.s1 - ft, o.t1, dB}, 1.0f, 10.0f);
        frame.box({sm - ft * 0.5f, o.t0 + ft, dA}, {sm + ft * 0.5f, o.t1 - ft, dB}, 1.0f, 10.0f);
        frame.box({o.s0 + ft, tt - ft * 0.5f, dA}, {o.s1 - ft, tt + ft * 0.5f, dB}, 1.0f, 10.0f);
    }
    if (o.sill)
        chunk(m_mat.concrete, b.side, z, b.frame).box({o.s0 - 0.07f, o.t0 - 0.07f, d}, {o.s1 + 0.07f, o.t0, d + 0.08f}, 1.0f, 10.0f);
}

void StreetGenerator::arcade(const Building& b, Rng& rng) {
    const float z = b.world(b.length * 0.5f, 0, 0).z;
    const int bays = std::max(2, static_cast<int>(std::lround(b.length / 3.2f)));
    const float bayW = b.length / static_cast<float>(bays), w = bayW * 0.5f;
    const float colR = 0.28f, thickness = 0.4f, depth = 3.0f;
    const float a = w - colR - 0.05f;                 // the arch's inner radius
    const float spring = b.groundHeight - 0.3f - w;  // where the arches spring from the capitals
    const float ceiling = spring + w;
    const int arcSegments = 4 * std::max(2, static_cast<int>(std::lround(3.0f * m_detail)));  // corners at 45° and 135°
    MeshBuilder& stone = chunk(m_mat.concrete, b.side, z, b.frame);
    for (int k = 0; k <= bays; ++k) {
        const float s = bayW * static_cast<float>(k), c = colR + 0.08f;
        stone.box({s - c, kKerb, -thickness * 0.5f - c}, {s + c, kKerb + 0.25f, -thickness * 0.5f + c}, 1.0f, 10.0f);
        stone.box({s - c, spring - 0.2f, -thickness * 0.5f - c}, {s + c, spring, -thickness * 0.5f + c}, 1.0f, 10.0f);
        stone.cylinder({s, kKerb + 0.25f, -thickness * 0.5f}, colR, spring - 0.2f - kKerb - 0.25f, segments(16),
                       cells(spring, cell(0.6f)), 1.0f, false);
    }
    MeshBuilder& wall = chunk(b.wall, b.side, z, b.frame);
    for (int k = 0; k < bays; ++k) {
        const glm::vec3 centre(bayW * (static_cast<float>(k) + 0.5f), spring, 0.0f);
        for (int i = 0; i < arcSegments; ++i) {
            const auto dir = [&](int j) {
                const float theta = kPi * static_cast<float>(j) / static_cast<float>(arcSegments);
                return glm::vec3(detCos(theta), detSin(theta), 0.0f);
            };
            const glm::vec3 d0 = dir(i), d1 = dir(i + 1);
            // Inner arc and the bay's square outline, both sampled along the same rays.
            const auto outer = [&](const glm::vec3& d) { return centre + d * (w / std::max(std::abs(d.x), d.y)); };
            const glm::vec3 p0 = centre + d0 * a, p1 = centre + d1 * a, q0 = outer(d0), q1 = outer(d1);
            const glm::vec3 back(0, 0, -thickness);
            wall.quad(p0, q0, q1, p1, {0, 0, 1}, b.wallUv);
            wall.quad(p0 + back, q0 + back, q1 + back, p1 + back, {0, 0, -1}, b.wallUv);
            wall.quad(p0, p1, p1 + back, p0 + back, -(d0 + d1), b.wallUv);  // the intrados faces the arch's centre
        }
    }
    const float c = cell(kFacadeCell), k = 1.0f / b.wallUv;
    wall.grid({0, b.groundHeight, 0}, {b.length, 0, 0}, {0, ceiling - b.groundHeight, 0}, {0, 0, 1}, cells(b.length, c),
              cells(b.groundHeight - ceiling, c), {0, -b.groundHeight * k}, {b.length * k, 0}, {0, (b.groundHeight - ceiling) * k});
    wall.grid({b.length, b.groundHeight, -thickness}, {-b.length, 0, 0}, {0, ceiling - b.groundHeight, 0}, {0, 0, -1},
              cells(b.length, c), 1, {0, 0}, {b.length * k, 0}, {0, (b.groundHeight - ceiling) * k});
    chunk(m_mat.concrete, b.side, z, b.frame)
        .grid({0, ceiling, -thickness}, {b.length, 0, 0}, {0, 0, thickness - depth}, {0, -1, 0}, cells(b.length, cell(1.0f)),
              cells(depth, cell(1.0f)), {0, 0}, {b.length / 2.0f, 0}, {0, depth / 2.0f});
    chunk(m_mat.pavement, b.side, z, b.frame)
        .grid({0, kKerb, 0}, {b.length, 0, 0}, {0, 0, -depth}, {0, 1, 0}, cells(b.length, cell(0.6f)), cells(depth, cell(0.6f)),
              {0, 0}, {b.length / 2.4f, 0}, {0, depth / 2.4f});
    // The shop fronts at the back of the arcade.
    for (int i = 0; i < bays; ++i) {
        const float s0 = bayW * static_cast<float>(i), s1 = s0 + bayW;
        const Opening o{s0 + 0.4f, s1 - 0.4f, 0.6f, 2.7f, 0.2f, rng.chance(0.4f) ? Opening::Fill::kLit : Opening::Fill::kGlass,
                        true};
        wallCell(b, s0, s1, kKerb, ceiling, -depth, &o);
        opening(b, o, -depth);
        if (i & 1) m_arcadeBulbs.push_back(b.world((s0 + s1) * 0.5f, ceiling - 0.4f, -depth * 0.5f));
    }
}

void StreetGenerator::balcony(const Building& b, float centre, float base) {
    const float z = b.world(b.length * 0.5f, 0, 0).z;
    chunk(m_mat.concrete, b.side, z, b.frame).box({centre - 1.1f, base - 0.15f, 0}, {centre + 1.1f, base, 1.2f}, 1.0f, cell(0.6f));
    MeshBuilder& rail = chunk(m_mat.rust, b.side, z, b.frame);
    const float railTop = base + 1.0f;
    rail.box({centre - 1.1f, railTop - 0.05f, 1.14f}, {centre + 1.1f, railTop, 1.2f}, 1.0f, 10.0f);
    rail.box({centre - 1.1f, railTop - 0.05f, 0}, {centre - 1.04f, railTop, 1.14f}, 1.0f, 10.0f);
    rail.box({centre + 1.04f, railTop - 0.05f, 0}, {centre + 1.1f, railTop, 1.14f}, 1.0f, 10.0f);
    const int front = std::max(4, static_cast<int>(std::lround(16.0f * m_detail)));
    for (int i = 0; i <= front; ++i) {
        const float s = centre - 1.07f + 2.14f * static_cast<float>(i) / static_cast<float>(front);
        rail.box({s - 0.012f, base, 1.155f}, {s + 0.012f, railTop - 0.05f, 1.18f}, 1.0f, 10.0f);
    }
    const int sideBars = std::max(2, static_cast<int>(std::lround(8.0f * m_detail)));
    for (int i = 0; i < sideBars; ++i) {
        const float d = 1.14f * static_cast<float>(i) / static_cast<float>(sideBars);
        rail.box({centre - 1.085f, base, d}, {centre - 1.06f, railTop - 0.05f, d + 0.025f}, 1.0f, 10.0f);
        rail.box({centre + 1.06f, base, d}, {centre + 1.085f, railTop - 0.05f, d + 0.025f}, 1.0f, 10.0f);
    }
}

// A ruined wall in its own frame: from s0 to s1 along x, standing on `base`, front face at z = d,
// with a jagged top up to maxHeight.
void StreetGenerator::brokenWall(MeshBuilder& m, float s0, float s1, float base, float d, float thickness, uint64_t seed,
                                 float maxHeight, float uvScale) {
    Rng rng(seed);  // its own stream: how many numbers it draws depends on the detail
    const int columns = cells(s1 - s0, cell(0.4f));
    std::vector<float> heights(static_cast<size_t>(columns + 1));
    float h = rng.range(0.3f, maxHeight);
    for (float& x : heights) {
        h = std::clamp(h + rng.range(-0.6f, 0.6f), 0.1f, maxHeight);
        x = h;
    }
    const float rowCell = cell(kFacadeCell);
    const glm::vec3 back(0, 0, -thickness);
    for (int i = 0; i < columns; ++i) {
        const float a = s0 + (s1 - s0) * static_cast<float>(i) / static_cast<float>(columns);
        const float b = s0 + (s1 - s0) * static_cast<float>(i + 1) / static_cast<float>(columns);
        const float ha = heights[static_cast<size_t>(i)], hb = heights[static_cast<size_t>(i + 1)];
        const int rows = cells(std::max(ha, hb), rowCell);
        for (int r = 0; r < rows; ++r) {
            const float f0 = static_cast<float>(r) / static_cast<float>(rows), f1 = static_cast<float>(r + 1) / static_cast<float>(rows);
            const glm::vec3 p0(a, base + ha * f0, d), p1(b, base + hb * f0, d), p2(b, base + hb * f1, d), p3(a, base + ha * f1, d);
            m.quad(p0, p1, p2, p3, {0, 0, 1}, uvScale);
            m.quad(p0 + back, p1 + back, p2 + back, p3 + back, {0, 0, -1}, uvScale);
        }
        const glm::vec3 ta(a, base + ha, d), tb(b, base + hb, d);
        m.quad(ta, tb, tb + back, ta + back, {0, 1, 0}, uvScale);
    }
    m.quad({s0, base, d}, {s0, base + heights.front(), d}, glm::vec3(s0, base + heights.front(), d) + back,
           glm::vec3(s0, base, d) + back, {-1, 0, 0}, uvScale);
    m.quad({s1, base, d}, {s1, base + heights.back(), d}, glm::vec3(s1, base + heights.back(), d) + back,
           glm::vec3(s1, base, d) + back, {1, 0, 0}, uvScale);
}

void StreetGenerator::alley() {
    const float z = (kAlleyNear + kAlleyFar) * 0.5f, width = kAlleyNear - kAlleyFar;
    const auto flat = [](float, float) { return kKerb; };
    chunk(m_mat.concrete, 1, z, glm::mat4(1.0f))
        .heightGrid(kFacade, kAlleyNear, kAlleyEnd, kAlleyFar, cells(kAlleyEnd - kFacade, cell(0.5f)), cells(width, cell(0.5f)), flat,
                    2.0f);
    // Walls closing the alley beyond the street's buildings: both sides and the far end.
    const float x0 = kFacade + kBuildingDepth, len = kAlleyEnd - x0, h = 9.0f, c = cell(kFacadeCell);
    MeshBuilder& brick = chunk(m_mat.brick, 1, z, glm::mat4(1.0f));
    brick.grid({x0, h, kAlleyNear}, {len, 0, 0}, {0, -h, 0}, {0, 0, -1}, cells(len, c), cells(h, c), {0, 0}, {len / 2, 0}, {0, h / 2});
    brick.grid({kAlleyEnd, h, kAlleyFar}, {-len, 0, 0}, {0, -h, 0}, {0, 0, 1}, cells(len, c), cells(h, c), {0, 0}, {len / 2, 0},
               {0, h / 2});
    Building endWall{facadeFrame({kAlleyEnd, 0, kAlleyFar}, {-1, 0, 0}), 1, width, 3, 3.8f, m_mat.brick, 2.0f, false, false, false};
    const Opening door{width * 0.5f - 0.6f, width * 0.5f + 0.6f, kKerb, 2.4f, 0.3f, Opening::Fill::kDoor, false};
    wallCell(endWall, 0, width, 0, endWall.height(), 0.0f, &door);
    opening(endWall, door, 0.0f);
    m_alleyBarrel = {kAlleyEnd - 2.0f, kKerb, z + 1.5f};

    // The chain-link fence across the alley mouth, with its posts.
    const float fx = kFacade + 3.0f;
    chunk(m_mat.fence, 1, z, glm::mat4(1.0f))
        .grid({fx, kKerb + 3.0f, kAlleyFar}, {0, 0, width}, {0, -3.0f, 0}, {-1, 0, 0}, cells(width, cell(0.75f)), cells(3.0f, cell(0.75f)),
              {0, 0}, {width, 0}, {0, 3.0f});
    for (int i = 0; i <= 2; ++i)
        chunk(m_mat.rust, 1, z, glm::mat4(1.0f))
            .cylinder({fx + 0.05f, kKerb, kAlleyFar + width * 0.5f * static_cast<float>(i)}, 0.04f, 3.1f, segments(8), 2, 1.0f, true);
}

void StreetGenerator::rubblePile(const glm::vec3& centre, float radius, int material, uint64_t seed) {
    Rng rng(seed);  // its own stream: the rock count depends on the detail
    MeshBuilder& m = chunk(material, centre.x < -kRoadHalf ? -1 : centre.x > kRoadHalf ? 1 : 0, centre.z, glm::mat4(1.0f));
    const int count = std::max(8, static_cast<int>(std::lround(70.0f * m_detail)));
    const int segs = std::max(4, static_cast<int>(std::lround(7.0f * m_detail))), rings = std::max(3, static_cast<int>(std::lround(4.0f * m_detail)));
    for (int i = 0; i < count; ++i) {
        const float r = radius * std::sqrt(rng.unit()), angle = rng.range(0.0f, 2.0f * kPi);
        const glm::vec3 p = centre + glm::vec3(detCos(angle) * r, 0.0f, detSin(angle) * r);
        const float mound = radius * 0.45f * (1.0f - (r / radius) * (r / radius));
        const float size = rng.range(0.12f, 0.45f);
        m.rock({p.x, groundY(p.x, p.z) + mound * rng.range(0.5f, 1.0f), p.z}, glm::vec3(size, size * rng.range(0.4f, 0.8f), size * rng.range(0.6f, 1.2f)),
               segs, rings, rng, 1.0f);
    }
    // A few broken slabs leaning in the pile.
    for (int i = 0; i < 3; ++i) {
        const float angle = rng.range(0.0f, 2.0f * kPi), r = radius * rng.range(0.2f, 0.7f);
        const glm::vec3 p = centre + glm::vec3(detCos(angle) * r, 0.0f, detSin(angle) * r);
        const glm::mat4 frame = translation({p.x, groundY(p.x, p.z) + 0.3f, p.z}) * rotationY(rng.range(0.0f, 2.0f * kPi)) *
                                rotationZ(rng.range(0.3f, 0.9f));
        chunk(m_mat.concrete, centre.x < -kRoadHalf ? -1 : centre.x > kRoadHalf ? 1 : 0, centre.z, frame)
            .box({-1.0f, -0.1f, -0.7f}, {1.0f, 0.1f, 0.7f}, 2.0f, cell(0.5f));
    }
}

void StreetGenerator::rubble() {
    Rng rng = stream(3);
    for (const glm::vec4& site : m_rubbleSites) rubblePile(glm::vec3(site), site.w, m_mat.rubble, rng.next());
    for (const glm::vec4& site : m_rubbleSites)
        if (rng.chance(0.6f)) m_burningRubble.push_back(glm::vec3(site) + glm::vec3(0, site.w * 0.4f, 0));
    // Ruined free-standing walls in and beside the road, each with rubble at its foot.
    const glm::vec4 ruins[] = {{-4.0f, 0, -31.0f, 0.4f}, {3.5f, 0, -74.0f, -0.3f}, {-7.5f, 0, -101.0f, 1.5f}};
    for (const glm::vec4& r : ruins) {
        const glm::vec3 p(r.x, 0.0f, r.z);
        const glm::mat4 frame = translation({p.x, groundY(p.x, p.z) - 0.1f, p.z}) * rotationY(r.w);
        brokenWall(chunk(m_mat.brick, 0, p.z, frame), -2.0f, 2.0f, 0.0f, 0.15f, 0.3f, rng.next(), 2.6f, 2.0f);
        rubblePile(p + glm::vec3(0.5f, 0, 1.2f), 1.5f, m_mat.rubble, rng.next());
        m_sparks.push_back(p + glm::vec3(0, 1.2f, 0));
    }
    // Debris strewn over the road and pavements, thickest around the craters.
    const int debris = static_cast<int>(std::lround(400.0f * m_detail));
    const int segs = std::max(4, static_cast<int>(std::lround(5.0f * m_detail)));
    for (int i = 0; i < debris; ++i) {
        glm::vec2 xz(rng.range(-kFacade + 0.3f, kFacade - 0.3f), rng.range(kStreetFar + 2.0f, kStreetNear - 2.0f));
        if (i % 3 == 0) {
            const Crater& c = m_craters[static_cast<size_t>(i / 3) % m_craters.size()];
            const float angle = rng.range(0.0f, 2.0f * kPi), r = c.radius * rng.range(0.9f, 2.0f);
            xz = c.centre + glm::vec2(detCos(angle), detSin(angle)) * r;
        }
        const float size = rng.range(0.04f, 0.18f);
        const int material = rng.chance(0.5f) ? m_mat.rubble : m_mat.brick;
        chunk(material, 0, xz.y, glm::mat4(1.0f))
            .rock({xz.x, groundY(xz.x, xz.y) + size * 0.3f, xz.y}, glm::vec3(size, size * 0.6f, size), segs, 3, rng, 0.5f);
    }
}

void StreetGenerator::props() {
    Rng rng = stream(4);
    // Shared meshes, modelled at the origin standing on y = 0.
    MeshBuilder crate("crate", m_mat.wood);
    crate.box({-0.48f, 0.0f, -0.48f}, {0.48f, 0.96f, 0.48f}, 1.0f, cell(0.5f));
    for (int i = 0; i < 4; ++i) {  // corner posts and the top and bottom boards
        const float sx = (i & 1) ? 1.0f : -1.0f, sz = (i & 2) ? 1.0f : -1.0f;
        crate.box({sx * 0.5f - 0.05f, 0.0f, sz * 0.5f - 0.05f}, {sx * 0.5f + 0.05f, 1.0f, sz * 0.5f + 0.05f}, 1.0f, 10.0f);
        for (float y : {0.0f, 0.9f}) {
            if (i < 2) crate.box({-0.5f, y, sx * 0.5f - 0.04f}, {0.5f, y + 0.1f, sx * 0.5f + 0.04f}, 1.0f, 10.0f);
            else crate.box({sx * 0.5f - 0.04f, y, -0.5f}, {sx * 0.5f + 0.04f, y + 0.1f, 0.5f}, 1.0f, 10.0f);
        }
    }
    const int crateMesh = addMesh(crate.finish());

    MeshBuilder barrel("barrel", m_mat.rust);
    barrel.cylinder({0, 0, 0}, 0.3f, 0.9f, segments(20), segments(6), 1.0f, true);
    for (float y : {0.22f, 0.64f}) barrel.cylinder({0, y, 0}, 0.315f, 0.04f, segments(20), 1, 1.0f, false);
    const int barrelMesh = addMesh(barrel.finish());

    MeshBuilder fire("fire_glow", m_mat.fireGlow);
    fire.ellipsoid({0, 0.05f, 0}, {0.24f, 0.12f, 0.24f}, segments(12), segments(6), 1.0f);
    const int fireMesh = addMesh(fire.finish());

    MeshBuilder sandbags("sandbag_wall", m_mat.cloth);
    for (int row = 0; row < 3; ++row)
        for (int i = 0; i < 9; ++i) {
            // Bags laid on a gentle arc, each course offset by half a bag.
            const float angle = (static_cast<float>(i) - 4.0f + (row & 1 ? 0.5f : 0.0f)) * 0.075f;
            sandbags.setTransform(rotationY(angle) * translation({0, 0.11f + 0.2f * static_cast<float>(row), -8.0f}));
            sandbags.ellipsoid({0, 0, 8.0f}, {0.31f, 0.11f, 0.18f}, segments(10), segments(6), 0.6f);
        }
    const int sandbagMesh = addMesh(sandbags.finish());

    MeshBuilder post("lamp_post", m_mat.rust);
    post.cylinder({0, 0, 0}, 0.16f, 0.6f, segments(12), 1, 1.0f, true);
    post.cylinder({0, 0.6f, 0}, 0.08f, 5.0f, segments(12), segments(5), 1.0f, true);
    post.box({-0.05f, 5.45f, -0.05f}, {1.3f, 5.55f, 0.05f}, 1.0f, cell(0.5f));
    post.box({1.0f, 5.3f, -0.18f}, {1.6f, 5.45f, 0.18f}, 1.0f, 10.0f);
    const int postMesh = addMesh(post.finish());
    MeshBuilder glow("lamp_glow", m_mat.lampGlow);
    glow.box({1.05f, 5.26f, -0.14f}, {1.55f, 5.3f, 0.14f}, 1.0f, 10.0f);
    const int glowMesh = addMesh(glow.finish());

    MeshBuilder apc("apc", m_mat.paint);
    apc.box({-1.2f, 0.5f, -2.6f}, {1.2f, 1.7f, 2.6f}, 2.0f, cell(0.5f));
    apc.box({-1.0f, 1.7f, -2.2f}, {1.0f, 2.0f, 1.6f}, 2.0f, cell(0.5f));
    apc.box({-0.7f, 2.0f, -1.0f}, {0.7f, 2.45f, 0.8f}, 2.0f, cell(0.5f));
    apc.setTransform(translation({0, 2.2f, 0.8f}) * rotationX(kPi * 0.5f));
    apc.cylinder({0, 0, 0}, 0.07f, 2.0f, segments(10), 2, 1.0f, true);
    for (int i = 0; i < 6; ++i) {
        const float x = (i & 1) ? 1.55f : -1.2f, zw = -1.7f + 1.7f * static_cast<float>(i / 2);
        apc.setTransform(translation({x, 0.5f, zw}) * rotationZ(kPi * 0.5f));
        apc.cylinder({0, 0, 0}, 0.5f, 0.35f, segments(16), 1, 1.0f, true);
    }
    const int apcMesh = m_apcMesh = addMesh(apc.finish());

    const auto place = [&](const char* name, int mesh, float x, float z, float yaw, float scale = 1.0f) -> Object& {
        Object& o = addObject(name, mesh, translation({x, groundY(x, z), z}) * rotationY(yaw) * scaling(scale));
        o.minScreenSize = o.minShadowMapSize = 0.004f;  // props drop out of shadow maps early
        return o;
    };
    // Crates stacked against the facades, in twos and threes.
    for (int stack = 0; stack < 12; ++stack) {
        const float side = (stack & 1) ? 1.0f : -1.0f;
        const float z = kStreetNear - 10.0f - 11.5f * static_cast<float>(stack) + rng.range(-2.0f, 2.0f);
        const float x = side * rng.range(kFacade - 1.6f, kFacade - 0.7f);
        const int n = rng.between(1, 3);
        for (int i = 0; i < n; ++i) {
            const float s = rng.range(0.75f, 1.0f);
            Object& o = place("crate", crateMesh, x + rng.range(-0.1f, 0.1f), z + static_cast<float>(i) * 1.05f, rng.range(-0.2f, 0.2f), s);
            if (i == 2) o.world = translation({0, s * 0.98f, -1.05f}) * o.world;  // stacked on the one before
        }
    }
    for (int i = 0; i < 4; ++i) place("crate", crateMesh, kFacade + rng.range(2.0f, 8.0f), kAlleyFar + rng.range(0.6f, 1.4f), rng.range(0.0f, 1.0f));
    const auto flames = [&](float x, float z, float y, float scale) {
        Object& o = addObject("fire", fireMesh, translation({x, y, z}) * scaling(scale));
        o.castsShadows = false;
    };
    // Barrels in small groups, some burning.
    for (int group = 0; group < 9; ++group) {
        const float side = (group & 1) ? -1.0f : 1.0f;
        const float z = kStreetNear - 16.0f - 15.0f * static_cast<float>(group) + rng.range(-3.0f, 3.0f);
        const float x = side * rng.range(kFacade - 2.5f, kFacade - 0.6f);
        const int n = rng.between(1, 4);
        for (int i = 0; i < n; ++i) {
            const float bx = x + rng.range(-0.7f, 0.7f), bz = z + rng.range(-0.7f, 0.7f);
            place("barrel", barrelMesh, bx, bz, rng.range(0.0f, 2.0f * kPi));
            if (i == 0 && group % 2 == 0) {
                flames(bx, bz, groundY(bx, bz) + 0.9f, 1.0f);
                m_fires.emplace_back(bx, groundY(bx, bz) + 1.4f, bz);
            }
        }
    }
    place("barrel", barrelMesh, m_alleyBarrel.x, m_alleyBarrel.z, 0.3f);
    flames(m_alleyBarrel.x, m_alleyBarrel.z, m_alleyBarrel.y + 0.9f, 1.0f);
    m_fires.push_back(m_alleyBarrel + glm::vec3(0, 1.4f, 0));
    for (const glm::vec3& f : m_burningRubble) {
        flames(f.x, f.z, f.y, 3.0f);
        m_fires.push_back(f + glm::vec3(0, 0.8f, 0));
    }
    // Sandbag barricades across parts of the road; two hold a firing soldier's muzzle flash.
    const glm::vec4 barricades[] = {{-2.5f, 0, -18.0f, 0.15f}, {3.0f, 0, -47.0f, -0.25f}, {-1.5f, 0, -84.0f, 0.1f},
                                    {2.5f, 0, -110.0f, 0.0f}, {-4.5f, 0, -64.0f, kPi * 0.5f}};
    for (const glm::vec4& b : barricades) place("sandbags", sandbagMesh, b.x, b.z, b.w);
    m_muzzles.emplace_back(glm::vec3(-2.3f, 1.35f, -18.6f), glm::normalize(glm::vec3(0.05f, -0.05f, -1.0f)));
    m_muzzles.emplace_back(glm::vec3(2.7f, 1.35f, -47.6f), glm::normalize(glm::vec3(-0.15f, -0.04f, -1.0f)));
    // Lamp posts every 12 m, staggered, the arm over the road.
    for (int side = -1; side <= 1; side += 2) {
        for (float z = kStreetNear - (side < 0 ? 6.0f : 12.0f); z > kStreetFar + 4.0f; z -= 12.0f) {
            if (side > 0 && z < kAlleyNear + 1.0f && z > kAlleyFar - 1.0f) continue;
            const float x = static_cast<float>(side) * (kFacade - 0.6f);
            const float yaw = side < 0 ? 0.0f : kPi;
            place("lamp_post", postMesh, x, z, yaw);
            Object& lampGlow = place("lamp_glow", glowMesh, x, z, yaw);
            lampGlow.castsShadows = false;
            m_lamps.push_back(lampGlow.world);
        }
    }
    // Vehicles: a parked APC with its lights on and a burnt-out wreck, both static.
    const glm::mat4 parked = translation({4.0f, groundY(4.0f, -96.0f), -96.0f}) * rotationY(kPi + 0.12f);
    addObject("apc_parked", apcMesh, parked);
    m_parkedVehicles.push_back(parked);
    addObject("apc_wreck", apcMesh, translation({-4.2f, groundY(-4.2f, -58.0f) - 0.25f, -58.0f}) * rotationY(0.7f) * rotationZ(0.08f));
    m_fires.emplace_back(-4.2f, 2.6f, -58.0f);
}

void StreetGenerator::dynamics() {
    MeshBuilder drone("drone", m_mat.paint);
    drone.ellipsoid({0, 0, 0}, {0.45f, 0.22f, 0.6f}, segments(16), segments(10), 1.0f);
    for (int i = 0; i < 4; ++i) {
        const float sx = (i & 1) ? 1.0f : -1.0f, sz = (i & 2) ? 1.0f : -1.0f;
        drone.box({std::min(0.0f, sx * 0.75f), -0.03f, sz * 0.5f - 0.03f}, {std::max(0.0f, sx * 0.75f), 0.03f, sz * 0.5f + 0.03f}, 1.0f, 10.0f);
        drone.cylinder({sx * 0.75f, 0.03f, sz * 0.5f}, 0.28f, 0.03f, segments(14), 1, 1.0f, true);
    }
    const int droneMesh = addMesh(drone.finish());
    const auto dynamic = [&](const char* name, int mesh, const glm::mat4& world, const Motion& motion) {
        Object& o = addObject(name, mesh, world);
        o.dynamic = true;
        o.motion = motion;
        o.minScreenSize = o.minShadowMapSize = 0.001f;
    };
    dynamic("drone_hover", droneMesh, translation({1.5f, 6.5f, -30.0f}),
            {.amplitude = {0.0f, 0.4f, 0.0f}, .frequency = 0.25f, .phase = 0.0f, .spinAxis = {0, 1, 0}, .spin = 0.6f});
    dynamic("drone_patrol", droneMesh, translation({-2.0f, 9.0f, -70.0f}),
            {.amplitude = {4.0f, 0.3f, 6.0f}, .frequency = 0.05f, .phase = 1.0f, .spinAxis = {0, 1, 0}, .spin = -0.2f});

    // The patrolling APC shares the parked one's mesh.
    dynamic("apc_patrol", m_apcMesh, translation({-2.8f, roadHeight(-2.8f, -120.0f), -120.0f}),
            {.amplitude = {0.0f, 0.0f, 14.0f}, .frequency = 0.02f, .phase = 0.0f, .spinAxis = {0, 1, 0}, .spin = 0.0f});

    // A shop sign swaying on its bracket over the right pavement.
    MeshBuilder sign("sign", m_mat.rust);
    sign.box({-0.6f, -0.75f, -0.03f}, {0.6f, 0.0f, 0.03f}, 1.2f, cell(0.3f));
    const int signMesh = addMesh(sign.finish());
    const glm::vec3 signAt(kFacade - 0.9f, 4.3f, -27.0f);
    chunk(m_mat.rust, 1, signAt.z, glm::mat4(1.0f)).box({signAt.x - 0.6f, 4.3f, signAt.z - 0.03f}, {kFacade, 4.38f, signAt.z + 0.03f}, 1.0f, 10.0f);
    dynamic("sign_swing", signMesh, translation(signAt) * rotationY(kPi * 0.5f),
            {.amplitude = {0.0f, 0.0f, 0.08f}, .frequency = 0.7f, .phase = 0.5f, .spinAxis = {0, 1, 0}, .spin = 0.0f});

    // A ventilation fan turning in a left-hand wall, its housing static.
    MeshBuilder fan("fan", m_mat.rust);
    fan.setTransform(rotationX(kPi * 0.5f));
    fan.cylinder({0, -0.04f, 0}, 0.08f, 0.08f, segments(12), 1, 1.0f, true);
    for (int i = 0; i < 4; ++i) {
        fan.setTransform(rotationZ(kPi * 0.5f * static_cast<float>(i) + 0.3f) * rotationX(0.3f));
        fan.box({0.06f, -0.09f, -0.01f}, {0.48f, 0.09f, 0.01f}, 1.0f, 10.0f);
    }
    const int fanMesh = addMesh(fan.finish());
    const glm::mat4 fanWorld = translation({-kFacade + 0.15f, 2.9f, -40.0f}) * rotationY(kPi * 0.5f);
    MeshBuilder& housing = chunk(m_mat.rust, -1, -40.0f, fanWorld);
    housing.box({-0.6f, -0.6f, -0.15f}, {0.6f, -0.52f, 0.05f}, 1.0f, 10.0f);
    housing.box({-0.6f, 0.52f, -0.15f}, {0.6f, 0.6f, 0.05f}, 1.0f, 10.0f);
    housing.box({-0.6f, -0.52f, -0.15f}, {-0.52f, 0.52f, 0.05f}, 1.0f, 10.0f);
    housing.box({0.52f, -0.52f, -0.15f}, {0.6f, 0.52f, 0.05f}, 1.0f, 10.0f);
    dynamic("fan_spin", fanMesh, fanWorld,
            {.amplitude = {0.0f, 0.0f, 0.0f}, .frequency = 0.0f, .phase = 0.0f, .spinAxis = {0, 0, 1}, .spin = 5.0f});
}

void StreetGenerator::lights() {
    Rng rng = stream(5);
    const glm::vec3 sodium(1.0f, 0.62f, 0.28f), warm(1.0f, 0.75f, 0.45f), fireColor(1.0f, 0.45f, 0.12f);
    const glm::vec3 spark(0.65f, 0.8f, 1.0f), white(0.95f, 0.97f, 1.0f);
    int lamp = 0;
    for (const glm::mat4& world : m_lamps) {
        const glm::vec3 head(world * glm::vec4(1.3f, 5.15f, 0.0f, 1.0f));
        if (lamp % 3 == 2) {  // every third lamp has a reflector: a spot straight down
            Light& l = addLight("lamp_spot" + std::to_string(lamp), LightType::kSpot, head, sodium, 6.0f, 12.0f);
            l.direction = glm::normalize(glm::vec3(0.0f, -1.0f, 0.0f) + glm::vec3(world * glm::vec4(0.15f, 0, 0, 0)));
            l.innerCone = 0.55f, l.outerCone = 0.8f;
            l.castsShadows = (lamp % 2) == 0;
            l.minShadowSize = 0.06f;
        } else {
            Light& l = addLight("lamp" + std::to_string(lamp), LightType::kPoint, head, sodium, 4.0f, rng.range(10.0f, 13.0f));
            l.minShadowSize = 0.08f;
        }
        ++lamp;
    }
    for (size_t i = 0; i < m_litWindows.size() && i < 48; ++i)
        addLight("window" + std::to_string(i), LightType::kPoint, m_litWindows[i], warm, rng.range(0.8f, 1.6f), rng.range(3.5f, 6.0f));
    for (size_t i = 0; i < m_arcadeBulbs.size(); ++i)
        addLight("arcade" + std::to_string(i), LightType::kPoint, m_arcadeBulbs[i], warm, 1.5f, 5.0f);
    for (size_t i = 0; i < m_fires.size(); ++i) {
        Light& l = addLight("fire" + std::to_string(i), LightType::kPoint, m_fires[i], fireColor, rng.range(4.0f, 6.0f),
                            rng.range(6.0f, 9.0f));
        l.castsShadows = i < 2;  // the two nearest fires throw shadows
        l.minShadowSize = 0.1f;
    }
    // Sparks from broken cables and ruins; the rig tops them up so there are at least 100 point
    // lights whatever the seed's window and fire counts.
    size_t points = 0;
    for (const Light& l : m_scene.lights) points += l.type == LightType::kPoint ? 1 : 0;
    while (m_sparks.size() < 20 || points + m_sparks.size() < 104) {
        const float side = rng.chance(0.5f) ? 1.0f : -1.0f;
        m_sparks.emplace_back(side * (kFacade - 0.3f), rng.range(2.5f, 7.0f), rng.range(kStreetFar + 4.0f, kStreetNear - 4.0f));
    }
    for (size_t i = 0; i < m_sparks.size(); ++i)
        addLight("spark" + std::to_string(i), LightType::kPoint, m_sparks[i], spark, rng.range(2.0f, 4.0f), rng.range(2.0f, 3.0f));

    for (size_t i = 0; i < m_searchlights.size(); ++i) {
        const auto& [p, target] = m_searchlights[i];
        Light& l = addLight("searchlight" + std::to_string(i), LightType::kSpot, p, white, 12.0f, 22.0f);
        l.direction = glm::normalize(target - p);
        l.innerCone = 0.12f, l.outerCone = 0.2f;
        l.castsShadows = true;
        l.minShadowSize = 0.02f;
        l.casterBias = 1.5f;  // a big background light: only large casters matter
    }
    for (const glm::mat4& v : m_parkedVehicles)
        for (float x : {-0.8f, 0.8f}) {
            Light& l = addLight("headlight" + std::string(x < 0 ? "L" : "R"), LightType::kSpot, glm::vec3(v * glm::vec4(x, 1.3f, 2.7f, 1.0f)),
                                white, 8.0f, 18.0f);
            l.direction = glm::normalize(glm::vec3(v * glm::vec4(0.0f, -0.12f, 1.0f, 0.0f)));
            l.innerCone = 0.25f, l.outerCone = 0.4f;
            l.castsShadows = x < 0;
            l.minShadowSize = 0.04f;
        }
    for (int i = 0; i < 8; ++i) {  // floodlights over doorways, pointing down and out
        const float side = (i & 1) ? 1.0f : -1.0f;
        const glm::vec3 p(side * (kFacade - 0.3f), 3.4f, kStreetNear - 8.0f - 16.0f * static_cast<float>(i));
        Light& l = addLight("flood" + std::to_string(i), LightType::kSpot, p, warm, 3.0f, 8.0f);
        l.direction = glm::normalize(glm::vec3(-side * 0.5f, -1.0f, 0.0f));
        l.innerCone = 0.6f, l.outerCone = 0.9f;
        l.castsShadows = i < 2;
        l.minShadowSize = 0.05f;
    }
    // Muzzle flashes: Frankenstein lights, shadowed inside the cone and a point light outside.
    for (size_t i = 0; i < m_muzzles.size(); ++i) {
        Light& l = addLight("muzzle" + std::to_string(i), LightType::kFrankenstein, m_muzzles[i].first, {1.0f, 0.85f, 0.55f}, 10.0f, 10.0f);
        l.direction = m_muzzles[i].second;
        l.innerCone = 0.35f, l.outerCone = 0.6f;
        l.castsShadows = true;
        l.minShadowSize = 0.01f;
        l.casterBias = 0.5f;  // include small casters: the flash is right next to them
    }
}

void StreetGenerator::cameras() {
    const auto camera = [&](const char* name, const glm::vec3& eye, const glm::vec3& target) {
        Camera c;
        c.name = name;
        c.world = glm::inverse(glm::lookAt(eye, target, glm::vec3(0.0f, 1.0f, 0.0f)));
        c.yfov = 1.0471976f;  // 60°
        c.znear = 0.1f;
        c.zfar = 300.0f;
        m_scene.cameras.push_back(c);
    };
    camera("street", {1.0f, 1.7f, 8.0f}, {-0.5f, 2.4f, -40.0f});
    camera("overview", {0.0f, 30.0f, 28.0f}, {0.0f, 0.0f, -50.0f});
    camera("alley", {kAlleyEnd - 2.5f, 1.7f, kAlleyFar + 2.5f}, {-4.0f, 3.0f, -60.0f});
}

}  // namespace

Scene buildStreet(const StreetOptions& options) { return StreetGenerator(options).build(); }

}  // namespace cf::render
