// StreetGenerator, the builder of builtin:street (street.cpp), shared by the files that build
// its parts in the order build() calls them:
//
//   street.cpp            materials, sun and sky, craters, the road and pavements, the cameras
//   street_buildings.cpp  the buildings (facades, openings, arcades, balconies), the alley, ruins
//                         and rubble
//   street_props.cpp      the shared prop meshes and their instances, the dynamic objects
//   street_lights.cpp     the lights, placed at what the earlier parts recorded
//
// Each part draws from its own random stream (stream(id)), so changing the detail, which
// changes how many numbers a part draws, never moves another part's geometry. A part trusts the
// earlier ones only through the members below: the craters (roadHeight), the rubble sites, the
// lit windows, lamps, fires, sparks, searchlights, vehicles and muzzles they recorded. Static
// geometry goes into the chunk meshes, ordered by (material, side, stretch) so the mesh order
// is deterministic.
#pragma once

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

#include "renderer/street.h"
#include "street_mesh.h"

namespace cf::render::street {

constexpr float kRoadHalf = 6.0f;
constexpr float kFacade = 9.5f;
constexpr float kKerb = 0.15f;  // pavement height above the road's edge
constexpr float kStreetNear = 12.0f, kStreetFar = -138.0f;
constexpr float kBuildingDepth = 12.0f;
constexpr float kChunk = 24.0f;  // length of street one static mesh covers
constexpr int kSunBakedChunk = 6;  // chunks from z = kStreetNear − 6 · kChunk = −132 on: the far end
constexpr float kAlleyNear = -56.0f, kAlleyFar = -62.0f, kAlleyEnd = kFacade + kBuildingDepth + 8.0f;
constexpr float kFloor = 3.2f;
constexpr float kFacadeCell = 0.5f;  // grid spacing of walls at detail 1 (the bake is per vertex)

struct Materials {
    int asphalt, pavement, concrete, brick, plaster, rust, paint, wood, cloth, glass, windowLit, interior, lampGlow,
        fireGlow, fence, banner, rubble, shopGlass;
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
        emitters();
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
    // `shop`: a ground-floor shop window: a dark shop behind a transparent pane (its own object).
    void opening(const Building& b, const Opening& o, float d, bool shop = false);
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
    void emitters();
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
            // The far end of the street (past the cascades' shadowed range from every camera):
            // the sun baked into its light map, with the bake's shadows.
            o.sunBaked = std::get<2>(key) >= kSunBakedChunk;
        }
        m_chunks.clear();
        // The shop windows' panes, one object each (the forward pass sorts and lights them one
        // by one), after the static chunks so the chunks keep their object order.
        for (MeshBuilder& pane : m_panes) {
            const int mesh = addMesh(pane.finish());
            Object& o = addObject(m_scene.meshes[static_cast<size_t>(mesh)].name, mesh, glm::mat4(1.0f));
            o.castsShadows = false;  // transparent: neither in the bake's occluders nor in the shadow maps
        }
        m_panes.clear();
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
    std::vector<MeshBuilder> m_panes;                             // the shop windows' glass, in build order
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

}  // namespace cf::render::street
