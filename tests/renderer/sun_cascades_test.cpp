// The sun's cascades (renderer/src/sun_cascades.h): the practical split, a fit that covers its
// slice, and the stable fit's promises — a radius and texel that do not change as the camera moves
// or turns, light-space axes fixed in world space, and an origin that moves by whole texels only —
// against the unstable fit, which breaks each of them.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <glm/gtc/matrix_transform.hpp>

#include "sun_cascades.h"

namespace cf::render {
namespace {

const glm::vec3 kTowardsSun = glm::normalize(glm::vec3(-0.38f, 0.53f, -0.76f));

Bounds sceneBounds() {
    Bounds b;
    b.min = {-60, -1, -80};
    b.max = {60, 40, 80};
    return b;
}

Camera cameraAt(const glm::vec3& eye, float yaw, float pitch) {
    Camera c;
    c.yfov = 0.9f;
    c.znear = 0.1f;
    c.world = glm::translate(glm::mat4(1), eye) * glm::rotate(glm::mat4(1), yaw, glm::vec3(0, 1, 0)) *
              glm::rotate(glm::mat4(1), pitch, glm::vec3(1, 0, 0));
    return c;
}

TEST(SunCascades, PracticalSplitBlendsLogarithmicAndUniform) {
    const std::vector<float> u = cascadeSplits(4, 0.5f, 100.0f, 0.0f);
    const std::vector<float> l = cascadeSplits(4, 0.5f, 100.0f, 1.0f);
    const std::vector<float> p = cascadeSplits(4, 0.5f, 100.0f, 0.75f);
    ASSERT_EQ(u.size(), 5u);
    for (size_t i = 0; i < 5; ++i) {
        EXPECT_NEAR(u[i], 0.5f + 99.5f * static_cast<float>(i) / 4, 1e-3f);
        EXPECT_NEAR(l[i], 0.5f * std::pow(200.0f, static_cast<float>(i) / 4), 1e-3f * l[i]);
        EXPECT_NEAR(p[i], 0.75f * l[i] + 0.25f * u[i], 1e-3f * p[i]);
        if (i > 0) {
            EXPECT_GT(p[i], p[i - 1]);
        }
    }
    EXPECT_EQ(p.front(), 0.5f);
    EXPECT_EQ(p.back(), 100.0f);
}

TEST(SunCascades, TheMapCoversItsSlice) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(-1, 1);
    for (int round = 0; round < 200; ++round) {
        const Camera cam = cameraAt({u(rng) * 40, 2 + u(rng), u(rng) * 60}, u(rng) * 3.1f, u(rng) * 0.6f);
        const std::vector<float> z = cascadeSplits(4, cam.znear, 60.0f, 0.75f);
        for (bool stable : {true, false})
            for (uint32_t i = 0; i < 4; ++i) {
                const CascadeFit f = fitCascade(cam, 16.0f / 9, z[i], z[i + 1], kTowardsSun, sceneBounds(), 1024, stable);
                const glm::mat4 m = f.worldToClip();
                const float ty = std::tan(cam.yfov / 2);
                for (float d : {z[i], z[i + 1]})
                    for (float sx : {-1.0f, 1.0f})
                        for (float sy : {-1.0f, 1.0f}) {
                            const glm::vec3 p(cam.world * glm::vec4(sx * d * ty * 16 / 9, sy * d * ty, -d, 1));
                            if (stable) {
                                EXPECT_LE(glm::distance(p, f.centre), f.radius * 1.0001f);
                            }
                            const glm::vec4 q = m * glm::vec4(p, 1);
                            EXPECT_GE(q.x, -1.0001f);
                            EXPECT_LE(q.x, 1.0001f);
                            EXPECT_GE(q.y, -1.0001f);
                            EXPECT_LE(q.y, 1.0001f);
                            // Depth covers the scene (nothing outside it casts or receives).
                            const Bounds b = sceneBounds();
                            if (glm::all(glm::greaterThanEqual(p, b.min)) && glm::all(glm::lessThanEqual(p, b.max))) {
                                EXPECT_GT(q.z, 0.0f);
                                EXPECT_LT(q.z, 1.0f);
                            }
                        }
            }
    }
}

TEST(SunCascades, TheStableFitMovesByWholeTexelsAndNeverTurns) {
    const Camera base = cameraAt({3, 1.7f, 10}, 0.3f, -0.1f);
    const std::vector<float> z = cascadeSplits(4, base.znear, 60.0f, 0.75f);
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(-1, 1);
    for (uint32_t i = 0; i < 4; ++i) {
        const CascadeFit f0 = fitCascade(base, 16.0f / 9, z[i], z[i + 1], kTowardsSun, sceneBounds(), 1024, true);
        EXPECT_EQ(std::exp2(std::round(std::log2(f0.texel))), f0.texel) << "the texel is a power of two";
        for (int round = 0; round < 100; ++round) {
            const Camera moved = cameraAt({3 + u(rng) * 5, 1.7f + u(rng), 10 + u(rng) * 5}, 0.3f + u(rng) * 3, -0.1f + u(rng) * 0.5f);
            const CascadeFit f = fitCascade(moved, 16.0f / 9, z[i], z[i + 1], kTowardsSun, sceneBounds(), 1024, true);
            EXPECT_EQ(f.radius, f0.radius);
            EXPECT_EQ(f.texel, f0.texel);
            for (int k = 0; k < 3; ++k) EXPECT_EQ(f.axes[k], f0.axes[k]);
            EXPECT_EQ(f.depthMin, f0.depthMin);
            EXPECT_EQ(f.depthRange, f0.depthRange);
            for (int k = 0; k < 2; ++k) {
                const float texels = (f.origin[k] - f0.origin[k]) / f0.texel;
                EXPECT_EQ(texels, std::round(texels)) << "the origin moved by a fraction of a texel";
            }
        }
    }
}

TEST(SunCascades, SubTexelMotionKeepsTheStableMapAndMovesTheUnstableOne) {
    // Translations under a texel and turns in place: the stable fit's transform does not change
    // while the sphere's centre stays in its texel; the unstable fit's changes with every move.
    const Camera base = cameraAt({3, 1.7f, 10}, 0.3f, -0.1f);
    const std::vector<float> z = cascadeSplits(4, base.znear, 60.0f, 0.75f);
    const CascadeFit s0 = fitCascade(base, 16.0f / 9, z[0], z[1], kTowardsSun, sceneBounds(), 1024, true);
    const CascadeFit u0 = fitCascade(base, 16.0f / 9, z[0], z[1], kTowardsSun, sceneBounds(), 1024, false);
    // Where the centre sits in its texel: the moves keep it inside.
    const glm::vec2 c(glm::dot(s0.axes[0], s0.centre), glm::dot(s0.axes[1], s0.centre));
    const glm::vec2 frac = (c - s0.origin) / s0.texel - glm::floor((c - s0.origin) / s0.texel);
    const float room = std::min({frac.x, 1 - frac.x, frac.y, 1 - frac.y}) * s0.texel;
    ASSERT_GT(room, 0.0f);
    int unstableChanged = 0, moves = 0;
    for (int k = 1; k <= 4; ++k) {
        const float step = room * 0.2f * static_cast<float>(k);
        for (const glm::vec3 dir : {glm::vec3(1, 0, 0), glm::vec3(0, 0, 1), glm::vec3(0, 1, 0)}) {
            const Camera moved = cameraAt(glm::vec3(base.world[3]) + dir * step, 0.3f, -0.1f);
            const CascadeFit s = fitCascade(moved, 16.0f / 9, z[0], z[1], kTowardsSun, sceneBounds(), 1024, true);
            const CascadeFit un = fitCascade(moved, 16.0f / 9, z[0], z[1], kTowardsSun, sceneBounds(), 1024, false);
            EXPECT_EQ(s.worldToClip(), s0.worldToClip()) << "a sub-texel move changed the stable map";
            unstableChanged += un.worldToClip() != u0.worldToClip();
            ++moves;
        }
        // A turn in place small enough to keep the centre in its texel.
        const float angle = step / (0.5f * (z[0] + z[1]) + s0.radius);
        const CascadeFit s = fitCascade(cameraAt(glm::vec3(base.world[3]), 0.3f + angle, -0.1f), 16.0f / 9, z[0], z[1], kTowardsSun,
                                        sceneBounds(), 1024, true);
        const CascadeFit un = fitCascade(cameraAt(glm::vec3(base.world[3]), 0.3f + angle, -0.1f), 16.0f / 9, z[0], z[1], kTowardsSun,
                                         sceneBounds(), 1024, false);
        EXPECT_EQ(s.worldToClip(), s0.worldToClip()) << "a small turn changed the stable map";
        unstableChanged += un.worldToClip() != u0.worldToClip();
        ++moves;
    }
    EXPECT_EQ(unstableChanged, moves) << "the unstable fit should re-sample on every move";
}

}  // namespace
}  // namespace cf::render
