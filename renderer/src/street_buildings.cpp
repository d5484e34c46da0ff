// builtin:street's buildings (street_generator.h): both rows of buildings and the one closing the
// far end, each with its facade cut into bays of windows, doors and shop fronts, arcades,
// balconies, trim, roof and party walls; the alley with its end wall and fence; the ruined
// walls and rubble piles. Relies on the craters (roadHeight, for rubble on the road) and the
// materials; records for later parts the lit windows, arcade bulbs, rubble sites, burning
// rubble, sparks, searchlights and the alley's barrel.
#include <algorithm>
#include <cmath>
#include <vector>

#include "street_generator.h"

namespace cf::render::street {
namespace {

glm::mat4 facadeFrame(const glm::vec3& origin, const glm::vec3& normal) {
    const glm::vec3 up(0.0f, 1.0f, 0.0f);
    glm::mat4 m(1.0f);
    m[0] = glm::vec4(glm::cross(up, normal), 0.0f);
    m[1] = glm::vec4(up, 0.0f);
    m[2] = glm::vec4(normal, 0.0f);
    m[3] = glm::vec4(origin, 1.0f);
    return m;
}

}  // namespace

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
            opening(b, o, 0.0f, f == 0 && o.fill == Fill::kGlass);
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

void StreetGenerator::opening(const Building& b, const Opening& o, float d, bool shop) {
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
    const int fillMaterial = o.fill == Fill::kLit            ? m_mat.windowLit
                             : o.fill == Fill::kDoor         ? m_mat.wood
                             : o.fill == Fill::kDark || shop ? m_mat.interior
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
    if (shop) {
        // The pane, between the frame's front and back faces (the frame's bars cut through it).
        MeshBuilder pane("shop_glass." + std::to_string(m_panes.size()), m_mat.shopGlass);
        pane.setTransform(b.frame);
        pane.grid({o.s0, o.t1, back + 0.04f}, {w, 0, 0}, {0, -h, 0}, {0, 0, 1}, 1, 1, {0, 0}, {1, 0}, {0, 1});
        m_panes.push_back(std::move(pane));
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
        opening(b, o, -depth, o.fill == Opening::Fill::kGlass);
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

}  // namespace cf::render::street
