// The path tracer against analytic answers: furnace, point, spot, sun and
// quad lights, NEE+MIS against BSDF sampling, the equirect mapping,
// thread-count independence and the bake's sampling options.
#include <cstring>
#include <functional>

#include <catch2/catch.hpp>

#include "core/errors.hpp"
#include "probe_math.hpp"
#include "render/embree_scene.hpp"
#include "render/path_tracer.hpp"
#include "scene/scene_loader.hpp"
#include "scene/shapes.hpp"

using namespace pp;
using namespace pp::test;

namespace {

RenderOptions options(int w, int h, int spp, int bounces, uint64_t seed = 7) {
    RenderOptions o;
    o.width = w;
    o.height = h;
    o.spp = spp;
    o.bounces = bounces;
    o.seed = seed;
    return o;
}

double meanRadiance(const PlanarImage& img, int c) {
    return weightedSum(img, c, [](auto&) { return 1.0; }) / (4 * Pi);
}

// A huge floor at y = 0, front side up.
Scene floorScene(float albedo) {
    Scene s;
    const uint32_t m = shapes::addMaterial(s, "floor", glm::vec3(albedo));
    shapes::addRectangle(s, {-100, 0, -100}, {0, 0, 200}, {200, 0, 0}, m);
    return s;
}

} // namespace

TEST_CASE("white furnace: emitting walls of albedo a give E times the truncated series", "[render]") {
    Scene s;
    const float a = 0.5f, E = 1.0f;
    const uint32_t m = shapes::addMaterial(s, "glow", glm::vec3(a), glm::vec3(E));
    shapes::addBox(s, glm::vec3(-1), glm::vec3(1), m, true);
    const EmbreeScene embree(s);
    const ProbeRenderer r(s, embree);
    for (int bounces : {0, 3, 200}) {
        // Camera sees E; the first hit's direct light adds E a; each bounce one more power of a.
        double expected = 0;
        for (int k = 0; k <= bounces + 1; ++k)
            expected += E * std::pow(a, k);
        RenderStats stats;
        const PlanarImage img = r.renderOne({0.1f, -0.2f, 0.3f}, 1, options(32, 16, 64, bounces), &stats);
        INFO("bounces " << bounces << " expected " << expected);
        CHECK(countNonFinite(img.pixels.data(), img.pixels.size()) == 0);
        CHECK(stats.nonFiniteSamples == 0);
        for (int c = 0; c < 3; ++c)
            CHECK(meanRadiance(img, c) == Approx(expected).epsilon(0.01));
        // Per pixel: 64 paths each, so only a loose bound; the mean above is the tight check.
        double worst = 0;
        for (float v : img.pixels)
            worst = std::max(worst, std::abs(v / expected - 1));
        INFO("worst pixel off by " << worst);
        CHECK(worst < (bounces == 0 ? 0.1 : bounces < 10 ? 0.2 : 0.3));
    }
}

TEST_CASE("point light over a diffuse floor: L = albedo/pi I cos / r^2", "[render]") {
    Scene s = floorScene(0.5f);
    Light l;
    l.type = LightType::Point;
    l.position = {0, 2, 0};
    l.intensity = glm::vec3(10, 5, 2);
    s.lights.push_back(l);
    const EmbreeScene embree(s);
    const ProbeRenderer r(s, embree);
    const glm::dvec3 p(0.5, 1, 0.3);
    const int W = 32, H = 16;
    const int spp = 64;
    const PlanarImage img = r.renderOne(glm::vec3(p), 3, options(W, H, spp, 0));
    auto floorRadiance = [&](const glm::dvec3& d) {
        if (d.y >= 0) return 0.0;
        const glm::dvec3 x = p + d * (-p.y / d.y);
        if (std::abs(x.x) > 100 || std::abs(x.z) > 100) return 0.0;
        const glm::dvec3 toLight = glm::dvec3(0, 2, 0) - x;
        const double r2 = glm::dot(toLight, toLight);
        return 0.5 / Pi * 10.0 * (toLight.y / std::sqrt(r2)) / r2;
    };
    for (int j = 0; j < H; ++j)
        for (int i = 0; i < W; ++i) {
            const float v = img.plane(0)[j * W + i];
            if (j < H / 2) {
                REQUIRE(v == 0.0f); // the light itself is not visible, the sky is black
            } else if (j > H / 2) {
                // The only noise is where the jitter falls in the pixel: allow 5 sigma of it.
                const double expected = pixelAverage(i, j, W, H, floorRadiance);
                const double second = pixelAverage(i, j, W, H, [&](const glm::dvec3& d) {
                    const double f = floorRadiance(d);
                    return f * f;
                });
                const double sigma = std::sqrt(std::max(0.0, second - expected * expected) / spp);
                INFO("pixel " << i << "," << j << " sigma " << sigma);
                REQUIRE(std::abs(v - expected) <= 5 * sigma + 1e-3 * expected);
                REQUIRE(img.plane(1)[j * W + i] == Approx(0.5 * v).epsilon(1e-4));
            }
        }
}

TEST_CASE("spot light: a point light inside its cone, nothing outside", "[render]") {
    Scene s = floorScene(0.8f);
    Light l;
    l.type = LightType::Spot;
    l.position = {0, 2, 0};
    l.direction = {0, -1, 0};
    l.angleDeg = 30;
    l.blend = 0.2f;
    l.intensity = glm::vec3(20);
    s.lights.push_back(l);
    const EmbreeScene embree(s);
    const ProbeRenderer r(s, embree);
    const int W = 32, H = 16;
    const PlanarImage img = r.renderOne({0, 1, 0}, 0, options(W, H, 16, 0));
    // Straight down the floor point is on the axis: full intensity, cos = 1, r = 2.
    double bottom = 0;
    for (int i = 0; i < W; ++i)
        bottom += img.plane(0)[(H - 1) * W + i] / W;
    CHECK(bottom == Approx(0.8 / Pi * 20 / 4).epsilon(0.02));
    // Just below the horizon the floor is far outside the 30° cone.
    for (int i = 0; i < W; ++i)
        CHECK(img.plane(0)[(H / 2) * W + i] == 0.0f);
}

TEST_CASE("sun: its disc holds L times its solid angle, the floor sees albedo/pi L Omega cos", "[render]") {
    Scene s = floorScene(0.5f);
    Light l;
    l.type = LightType::Sun;
    l.direction = glm::normalize(glm::vec3(0.3f, -1, 0.1f));
    l.radiance = glm::vec3(100);
    l.angleDeg = 8;
    s.lights.push_back(l);
    const EmbreeScene embree(s);
    const ProbeRenderer r(s, embree);
    const PlanarImage img = r.renderOne({0, 1, 0}, 0, options(64, 32, 256, 0));
    const double omega = 2 * Pi * (1 - std::cos(glm::radians(4.0)));
    const double disc = weightedSum(img, 0, [](const glm::dvec3& d) { return d.y > 0 ? 1.0 : 0.0; });
    CHECK(disc == Approx(100 * omega).epsilon(0.04));
    const double cosSun = -l.direction.y;
    double bottom = 0;
    for (int i = 0; i < 64; ++i)
        bottom += img.plane(0)[31 * 64 + i] / 64;
    CHECK(bottom == Approx(0.5 / Pi * 100 * omega * cosSun).epsilon(0.01));
}

TEST_CASE("quad light: upper hemisphere irradiance and floor radiance match the form factor", "[render]") {
    Scene s = floorScene(0.5f);
    const float L = 5;
    shapes::addQuadLight(s, {-1, 2, -1}, {2, 0, 0}, {0, 0, 2}, glm::vec3(L));
    const EmbreeScene embree(s);
    const ProbeRenderer r(s, embree);
    const int W = 64, H = 32;
    RenderStats stats;
    const PlanarImage img = r.renderOne({0, 1, 0}, 11, options(W, H, 16, 0), &stats);
    // The probe 1 m under the centre of the 2 m square sees its radiance directly.
    const double up = weightedSum(img, 0, [](const glm::dvec3& d) { return std::max(0.0, d.y); });
    CHECK(up == Approx(L * Pi * 4 * formFactorCorner(1, 1, 1)).epsilon(0.01));
    // The floor 2 m under it: L_floor = albedo/pi E, E = L pi F; the bottom row looks straight down.
    double bottom = 0;
    for (int i = 0; i < W; ++i)
        bottom += img.plane(0)[(H - 1) * W + i] / W;
    CHECK(bottom == Approx(0.5 * L * 4 * formFactorCorner(1, 1, 2)).epsilon(0.03));
    CHECK(stats.rays > 0);
    CHECK(stats.samples == uint64_t(W) * H * 16);
}

TEST_CASE("NEE with MIS and BSDF-only sampling agree on area lights", "[render]") {
    Scene s;
    const uint32_t wall = shapes::addMaterial(s, "wall", glm::vec3(0.6f, 0.5f, 0.4f));
    const uint32_t glow = shapes::addMaterial(s, "glow", glm::vec3(0.3f), glm::vec3(2, 4, 1));
    shapes::addBox(s, {-2, 0, -2}, {2, 3, 2}, wall, true);
    shapes::addBox(s, {1, 0, 1}, {1.8f, 0.6f, 1.8f}, glow, false);
    shapes::addQuadLight(s, {-1, 2.99f, -1}, {1.5f, 0, 0}, {0, 0, 1.5f}, glm::vec3(6, 6, 5));
    const EmbreeScene embree(s);
    const ProbeRenderer r(s, embree);
    // Measured spread of the probe mean over seeds: 0.3 % (MIS, 2048 spp), 0.2 % (BSDF, 8192 spp).
    RenderOptions mis = options(16, 8, 2048, 1);
    RenderOptions bsdf = mis;
    bsdf.bsdfOnly = true;
    bsdf.spp = 8192;
    const PlanarImage a = r.renderOne({-0.5f, 1.2f, 0.3f}, 5, mis);
    const PlanarImage b = r.renderOne({-0.5f, 1.2f, 0.3f}, 5, bsdf);
    for (int c = 0; c < 3; ++c) {
        INFO("channel " << c);
        CHECK(meanRadiance(a, c) == Approx(meanRadiance(b, c)).epsilon(0.015));
    }
}

// Two closed 4 × 3 × 4 m rooms side by side, each with a ceiling lamp; lamp 0 (the left room's)
// at x0.
Scene twoClosedRooms(float x0) {
    Scene s;
    const uint32_t wall = shapes::addMaterial(s, "wall", glm::vec3(0.6f));
    shapes::addBox(s, {-4.2f, 0, 0}, {-0.2f, 3, 4}, wall, true);
    shapes::addBox(s, {0.2f, 0, 0}, {4.2f, 3, 4}, wall, true);
    shapes::addQuadLight(s, {x0, 2.99f, 1.5f}, {1, 0, 0}, {0, 0, 1}, glm::vec3(8, 6, 4));
    shapes::addQuadLight(s, {1.7f, 2.99f, 1.5f}, {1, 0, 0}, {0, 0, 1}, glm::vec3(4, 6, 8));
    return s;
}

TEST_CASE("a lamp moved behind a wall changes no pixel of a probe that does not see it", "[render]") {
    // Each light is sampled on its own, by probabilities that the lights the probe does not see
    // do not enter (docs/renderer.md): the right room's probe keeps its bits, the left one's not.
    const Scene before = twoClosedRooms(-3.2f), after = twoClosedRooms(-2.2f);
    const EmbreeScene eb(before), ea(after);
    const ProbeRenderer rb(before, eb), ra(after, ea);
    const RenderOptions o = options(32, 16, 4, 2);
    const glm::vec3 right(2.2f, 1.5f, 2.0f), left(-2.2f, 1.5f, 2.0f);
    CHECK(rb.renderOne(right, 3, o).pixels == ra.renderOne(right, 3, o).pixels);
    CHECK(rb.renderOne(left, 4, o).pixels != ra.renderOne(left, 4, o).pixels);
}

// A 4 × 3 × 4 m room with a small lamp and, through a 1 m doorway, a room of a brighter lamp
// (`second`: whether it is there).
Scene doorwayRooms(bool second) {
    const std::string opening = R"("openings": [{"min": [-0.1, 0, 1.5], "max": [0.3, 2.2, 2.5]}])";
    std::string j = R"({"name": "doorway", "materials": {"wall": {"albedo": [0.6, 0.5, 0.4]}},
      "shapes": [{"type": "room", "min": [-4, 0, 0], "max": [0, 3, 4], "material": "wall", )" +
                    opening + R"(},
                 {"type": "room", "min": [0.2, 0, 0], "max": [4.2, 3, 4], "material": "wall", )" +
                    opening + R"(},
                 {"type": "room", "min": [0, 0, 1.5], "max": [0.2, 2.2, 2.5], "material": "wall", )" +
                    opening + R"(}],
      "lights": [{"type": "quad", "corner": [-3.5, 2.99, 3.0], "u": [0.5, 0, 0], "v": [0, 0, 0.5], "radiance": [4, 6, 8]})";
    if (second)
        j +=
            R"(, {"type": "quad", "corner": [2.7, 2.99, 1.5], "u": [1, 0, 0], "v": [0, 0, 1], "radiance": [16, 12, 8]})";
    j += R"(], "sky": {"radiance": [0, 0, 0]}})";
    return loadSceneText(j, ".", "doorway.json");
}

TEST_CASE("a probe's light from a lamp it does not see: the mean of paths that count every lamp seen",
          "[render]") {
    // The lamp of the room beside lights this one through its doorway; the probe in the corner
    // does not see it, so its NEE samples that lamp rarely, each sample weighted up. radiance()
    // paths count every light seen (no probe says otherwise): the same mean over the sphere, and
    // it holds that lamp's light. Measured over seeds 1-4 at 32768 spp and 2^22 paths: within
    // 1.2 % of each other, either way (at 8192 and 2^20, twice that).
    const Scene s = doorwayRooms(true), one = doorwayRooms(false);
    const EmbreeScene embree(s), embreeOne(one);
    const ProbeRenderer r(s, embree), rOne(one, embreeOne);
    const RenderOptions o = options(16, 8, 8192, 1, 3);
    const glm::vec3 p(-3.2f, 1.2f, 0.4f);
    const PlanarImage probe = r.renderOne(p, 5, o), alone = rOne.renderOne(p, 5, o);
    const size_t n = size_t(1) << 20;
    glm::dvec3 paths(0.0);
    for (size_t k = 0; k < n; ++k) {
        const double u = (double(k) + 0.5) / double(n), phi = 2.399963229728653 * double(k); // golden spiral
        const double y = 1.0 - 2.0 * u, rho = std::sqrt(std::max(0.0, 1.0 - y * y));
        const glm::vec3 d(float(rho * std::cos(phi)), float(y), float(rho * std::sin(phi)));
        paths += glm::dvec3(r.radiance(p, d, 0x9e3779b97f4a7c15ull * (k + 1), 0.01f, o)) / double(n);
    }
    auto mean = [](const PlanarImage& img, int c) {
        return weightedSum(img, c, [](const glm::dvec3&) { return 1.0; }) / (4 * Pi);
    };
    for (int c = 0; c < 3; ++c) {
        INFO("channel " << c);
        CHECK(mean(probe, c) == Approx(paths[c]).epsilon(0.03));
        CHECK(mean(probe, c) > 1.1 * mean(alone, c)); // the second lamp's light is there
    }
}

TEST_CASE("equirect mapping: the +X wall is at phi = 0 (columns 0 and W-1), theta = pi/2", "[render]") {
    Scene s;
    const uint32_t black = shapes::addMaterial(s, "black", glm::vec3(0.0f));
    const uint32_t glow = shapes::addMaterial(s, "glow", glm::vec3(0.0f), glm::vec3(3.0f));
    shapes::addBox(s, glm::vec3(-1), glm::vec3(1), black, true);
    shapes::addRectangle(s, {0.999f, -1, -1}, {0, 0, 2}, {0, 2, 0}, glow); // front towards -X
    const EmbreeScene embree(s);
    const ProbeRenderer r(s, embree);
    const int W = 32, H = 16;
    const PlanarImage img = r.renderOne({0, 0, 0}, 0, options(W, H, 4, 2));
    for (int j = 0; j < H; ++j)
        for (int i = 0; i < W; ++i) {
            const glm::dvec3 d = pixelDirection(i, j, W, H);
            INFO("pixel " << i << "," << j);
            if (d.x > 0.85) REQUIRE(img.plane(0)[j * W + i] == 3.0f);
            if (d.x < -0.1) REQUIRE(img.plane(0)[j * W + i] == 0.0f);
        }
    CHECK(img.plane(0)[(H / 2) * W + 0] == 3.0f);
    CHECK(img.plane(0)[(H / 2) * W + W - 1] == 3.0f);
    CHECK(img.plane(0)[(H / 2) * W + W / 2] == 0.0f);
}

TEST_CASE("probes are bit-identical for any thread count and batch", "[render]") {
    const Scene s = shapes::proceduralLevel(3);
    const EmbreeScene embree(s);
    const ProbeRenderer r(s, embree);
    const std::vector<glm::vec3> pos = {{2, 1.5f, 3}, {10, 1, 2}, {20, 2, 4}};
    const std::vector<uint64_t> ids = {4, 17, 99};
    RenderOptions o = options(32, 16, 2, 2);
    const size_t n = size_t(3) * 32 * 16;
    std::vector<float> one(3 * n), two(3 * n);
    o.threads = 1;
    r.render(pos, ids, o, one.data());
    o.threads = 2;
    r.render(pos, ids, o, two.data());
    CHECK(std::memcmp(one.data(), two.data(), one.size() * sizeof(float)) == 0);
    const PlanarImage single = r.renderOne(pos[1], ids[1], o);
    CHECK(std::memcmp(single.pixels.data(), one.data() + n, n * sizeof(float)) == 0);
    // Another seed gives another picture.
    o.seed = 2;
    const PlanarImage other = r.renderOne(pos[1], ids[1], o);
    CHECK(std::memcmp(other.pixels.data(), one.data() + n, n * sizeof(float)) != 0);
    CHECK(countNonFinite(one.data(), one.size()) == 0);
}

TEST_CASE("EmbreeScene: counts, normals, materials and queries", "[render]") {
    Scene s;
    const uint32_t wall = shapes::addMaterial(s, "wall", glm::vec3(0.5f));
    const uint32_t glow = shapes::addMaterial(s, "glow", glm::vec3(0.5f), glm::vec3(1.0f));
    shapes::addBox(s, glm::vec3(0), glm::vec3(4), wall, true);
    shapes::addBox(s, glm::vec3(1), glm::vec3(2), glow, false);
    shapes::addQuadLight(s, {0, 3.9f, 0}, {1, 0, 0}, {0, 0, 1}, glm::vec3(1));
    const EmbreeScene e(s);
    CHECK(e.triangleCount() == 24);
    CHECK(e.quadLightCount() == 1);
    REQUIRE(e.emissiveTriangles().size() == 12);
    double area = 0;
    for (const auto& t : e.emissiveTriangles())
        area += t.area;
    CHECK(area == Approx(6.0));
    // Down from the centre of the top of the small box: its +Y face, front side up.
    const Hit h = e.intersect({1.5f, 3, 1.5f}, {0, -1, 0});
    REQUIRE(h.valid());
    CHECK_FALSE(h.quadLight);
    CHECK(h.t == Approx(1.0f));
    CHECK(e.material(h.prim) == glow);
    CHECK(e.normal(h.prim).y == Approx(1.0f));
    // Up from beside it: the quad light, then with surfaces only the ceiling behind it.
    const Hit q = e.intersect({0.5f, 1, 0.5f}, {0, 1, 0});
    REQUIRE(q.valid());
    CHECK(q.quadLight);
    CHECK(q.t == Approx(2.9f));
    const Hit c = e.intersect({0.5f, 1, 0.5f}, {0, 1, 0}, 0, 1e30f, MaskSurfaces);
    CHECK_FALSE(c.quadLight);
    CHECK(c.t == Approx(3.0f));
    CHECK(e.normal(c.prim).y == Approx(-1.0f)); // the room's ceiling faces inward
    CHECK(e.occluded({0.5f, 1, 0.5f}, {0, 1, 0}, 0, 10));
    CHECK_FALSE(e.occluded({0.5f, 1, 0.5f}, {0, 1, 0}, 0, 2.5f));
    CHECK(e.surfaceWithin({3.5f, 3.5f, 3.5f}, 0.6f));
    CHECK_FALSE(e.surfaceWithin({3, 3, 3}, 0.9f));
    CHECK(e.closestSurfaceDistance({2.5f, 1.5f, 1.5f}, 10) == Approx(0.5f));
    Ray16Input rays;
    for (int k = 0; k < 16; ++k) {
        rays.valid[k] = k < 15 ? -1 : 0;
        rays.ox[k] = 0.55f + 0.1f * k;
        rays.oy[k] = 1.5f;
        rays.oz[k] = 3.5f;
        rays.dx[k] = 0;
        rays.dy[k] = 0;
        rays.dz[k] = -1;
        rays.tnear[k] = 0;
        rays.tfar[k] = 1e30f;
    }
    Hit hits[16];
    bool occ[16];
    e.intersect16(rays, hits, true);
    e.occluded16(rays, occ);
    for (int k = 0; k < 16; ++k) {
        INFO("lane " << k);
        const float x = 0.55f + 0.1f * k;
        if (k == 15) {
            CHECK_FALSE(hits[k].valid());
            CHECK_FALSE(occ[k]);
        } else {
            CHECK(hits[k].t == Approx(x > 1 && x < 2 ? 1.5f : 3.5f));
            CHECK(occ[k]);
        }
    }
}

TEST_CASE("EmbreeScene: a scene it refuses half-way through the build throws and can be built again",
          "[render]") {
    // The device and scene handles exist when these checks throw; they are owned (RAII), so the
    // throw releases them (a leak would show under the sanitizer build) and the next build works.
    Scene bad;
    shapes::addMaterial(bad, "wall", glm::vec3(0.5f));
    shapes::addBox(bad, glm::vec3(0), glm::vec3(1), 0, true);
    bad.meshes[0].triangles[3].y = 9999;
    for (int k = 0; k < 20; ++k)
        CHECK_THROWS_WITH(EmbreeScene(bad), Catch::Contains("indexes past its vertices"));
    Scene noMaterial = bad;
    noMaterial.meshes[0].triangles[3].y = 1;
    noMaterial.meshes[0].materialIds[5] = 7;
    CHECK_THROWS_WITH(EmbreeScene(noMaterial), Catch::Contains("names material 7"));
    noMaterial.meshes[0].materialIds[5] = 0;
    const EmbreeScene good(noMaterial);
    CHECK(good.triangleCount() == 12);
}

TEST_CASE("a level translated by 500 m gets the same direct light within 0.05 %", "[render]") {
    // Shadow rays start off the surface by the hit point's own rounding error (offsetRayOrigin),
    // not by a fraction of the scene's extent: the offset moves the shading point towards the
    // light and brightens it, so an offset that grew with the distance from the origin would show
    // as a bias here (the earlier 2e-5 (1 + extent) made it +0.9 %).
    auto render = [](glm::vec3 shift) {
        Scene s;
        const uint32_t m = shapes::addMaterial(s, "floor", glm::vec3(0.5f));
        shapes::addRectangle(s, shift + glm::vec3(-20, 0, -20), {0, 0, 40}, {40, 0, 0}, m);
        shapes::addBox(s, shift + glm::vec3(-30, -1, -30), shift + glm::vec3(30, 10, 30), m, true);
        Light l;
        l.type = LightType::Point;
        l.position = shift + glm::vec3(0, 1.5f, 0);
        l.intensity = glm::vec3(10.0f);
        s.lights.push_back(l);
        const EmbreeScene embree(s);
        const ProbeRenderer r(s, embree);
        const PlanarImage img = r.renderOne(shift + glm::vec3(0.3f, 0.5f, 0.2f), 5, options(64, 32, 8, 0));
        double sum = 0;
        for (int j = 16; j < 32; ++j) // the floor half
            for (int i = 0; i < 64; ++i)
                sum += img.plane(0)[j * 64 + i];
        return sum;
    };
    const double atOrigin = render(glm::vec3(0.0f));
    const double far = render(glm::vec3(500.0f, 500.0f, -500.0f));
    INFO("at the origin " << atOrigin << ", 500 m away " << far);
    REQUIRE(atOrigin > 0.0);
    CHECK(std::abs(far / atOrigin - 1.0) < 5e-4);
}

namespace {

// ‖a − ref‖ / ‖ref‖ over rows [j0, j1) of channel 0, ΔΩ-weighted.
double rowsL2(const PlanarImage& a, const PlanarImage& ref, int j0, int j1) {
    double diff = 0, norm = 0;
    for (int j = j0; j < j1; ++j) {
        const double dOmega = std::cos(Pi * j / a.height) - std::cos(Pi * (j + 1) / a.height);
        for (int i = 0; i < a.width; ++i) {
            const size_t px = size_t(j) * a.width + i;
            diff += dOmega * std::pow(double(a.plane(0)[px]) - ref.plane(0)[px], 2);
            norm += dOmega * std::pow(double(ref.plane(0)[px]), 2);
        }
    }
    return std::sqrt(diff / norm);
}

// One sampling option against the sampling before it, at the probe {0, 1, 0} (id 3) of r's scene,
// 64×32, 4 spp, seeds 1–4: the mean relative L2 over rows [j0, j1) against a plain 1024-spp
// render, `before` setting up the sampling before and `after` the option; each image of the
// option is handed to `check` with the reference and its options.
struct Compared {
    double before = 0, after = 0;
};

// The form-factor case's 2 × 2 m quad light of radiance L, 1 m above the probe at {0, 1, 0}.
Scene quadOverFloor(float L) {
    Scene s = floorScene(0.5f);
    shapes::addQuadLight(s, {-1, 2, -1}, {2, 0, 0}, {0, 0, 2}, glm::vec3(L));
    return s;
}
constexpr int CW = 64, CH = 32;
Compared compareSampling(const Scene& scene, int j0, int j1,
                         const std::function<void(RenderOptions&)>& before,
                         const std::function<void(RenderOptions&)>& after,
                         const std::function<void(const PlanarImage&, const PlanarImage&,
                                                  const RenderOptions&, const ProbeRenderer&)>& check) {
    const EmbreeScene embree(scene);
    const ProbeRenderer r(scene, embree);
    const PlanarImage ref = r.renderOne({0, 1, 0}, 3, options(CW, CH, 1024, 0));
    Compared out;
    for (uint64_t seed = 1; seed <= 4; ++seed) {
        RenderOptions o = options(CW, CH, 4, 0, seed);
        before(o);
        out.before += rowsL2(r.renderOne({0, 1, 0}, 3, o), ref, j0, j1) / 4;
        after(o);
        const PlanarImage img = r.renderOne({0, 1, 0}, 3, o);
        out.after += rowsL2(img, ref, j0, j1) / 4;
        check(img, ref, o, r);
    }
    return out;
}

} // namespace

TEST_CASE("stratified pixels: the grid of spp, a light's solid angle kept, its edges converge faster",
          "[render]") {
    CHECK(pixelStrata(1) == glm::ivec2(1, 1));
    CHECK(pixelStrata(4) == glm::ivec2(2, 2));
    CHECK(pixelStrata(6) == glm::ivec2(2, 3));
    CHECK(pixelStrata(7) == glm::ivec2(1, 7));
    CHECK(pixelStrata(8) == glm::ivec2(2, 4));
    // The quad light of the form-factor case: the upper hemisphere sees only it, so its noise
    // is the pixels' coverage of the light's edges, which the jitter alone decides.
    const float L = 5;
    const Compared e = compareSampling(
        quadOverFloor(L), 0, CH / 2, [](RenderOptions&) {}, [](RenderOptions& o) { o.stratifyPixels = true; },
        [&](const PlanarImage& img, const PlanarImage&, const RenderOptions&, const ProbeRenderer&) {
            // Unbiased: the light's ΔΩ-weighted sum is its solid angle times L at 4 spp.
            const double up = weightedSum(img, 0, [](const glm::dvec3& d) { return std::max(0.0, d.y); });
            CHECK(up == Approx(L * Pi * 4 * formFactorCorner(1, 1, 1)).epsilon(0.01));
        });
    // Measured: 0.068 against 0.092 (0.68).
    INFO("rel. L2 of the upper half at 4 spp: independent " << e.before << ", stratified " << e.after);
    CHECK(e.after < 0.8 * e.before);
}

TEST_CASE("suns apart: the same light under a roof, the lamp's samples kept", "[render]") {
    // A point light under a wide roof that shades the floor from a bright sun: picked by weight,
    // the sun takes most of the light samples and its shadow rays all hit the roof.
    Scene s = floorScene(0.5f);
    const uint32_t roofMaterial = shapes::addMaterial(s, "roof", glm::vec3(0.5f));
    shapes::addBox(s, {-60, 3, -60}, {60, 3.2f, 60}, roofMaterial, false);
    Light lamp;
    lamp.type = LightType::Point;
    lamp.position = {0.5f, 2, 0};
    lamp.intensity = glm::vec3(10);
    s.lights.push_back(lamp);
    Light sun;
    sun.type = LightType::Sun;
    sun.direction = glm::normalize(glm::vec3(0.3f, -0.45f, 1.0f));
    sun.radiance = glm::vec3(1e5f);
    sun.angleDeg = 0.53f;
    s.lights.push_back(sun);
    const Compared e = compareSampling(
        s, 0, CH, [](RenderOptions&) {}, [](RenderOptions& o) { o.sunsApart = true; },
        [](const PlanarImage& img, const PlanarImage& ref, const RenderOptions&, const ProbeRenderer&) {
            for (int c = 0; c < 3; ++c)
                CHECK(meanRadiance(img, c) == Approx(meanRadiance(ref, c)).epsilon(0.02));
        });
    // Measured: 0.060 against 0.48.
    INFO("rel. L2 at 4 spp: the sun picked by weight " << e.before << ", apart " << e.after);
    CHECK(e.after < 0.3 * e.before);
}

TEST_CASE("stratified paths: the floor under a quad light keeps its form factor, its noise falls",
          "[render]") {
    // The floor's light is the light sample on the quad and the bounce towards it (MIS), the
    // dimensions stratifyPaths spreads over a pixel's samples; the camera jitter barely matters.
    const float L = 5;
    const Compared e = compareSampling(
        quadOverFloor(L), CH - 4, CH, [](RenderOptions&) {}, [](RenderOptions& o) { o.stratifyPaths = true; },
        [&](const PlanarImage& img, const PlanarImage&, const RenderOptions&, const ProbeRenderer&) {
            // Unbiased: the bottom row, straight down, is albedo L F (the test of the quad light).
            double bottom = 0;
            for (int i = 0; i < CW; ++i)
                bottom += img.plane(0)[(CH - 1) * CW + i] / CW;
            CHECK(bottom == Approx(0.5 * L * 4 * formFactorCorner(1, 1, 2)).epsilon(0.03));
        });
    // Measured: 0.048 against 0.100.
    INFO("rel. L2 of the floor under the light at 4 spp: independent " << e.before << ", stratified "
                                                                       << e.after);
    CHECK(e.after < 0.8 * e.before);
}

TEST_CASE("emission spp: a quad light's solid angle kept, its edges converge faster, the aux holds it",
          "[render]") {
    const float L = 5;
    const Compared e = compareSampling(
        quadOverFloor(L), 0, CH / 2, [](RenderOptions& o) { o.stratifyPixels = true; },
        [](RenderOptions& o) { o.emissionSpp = 16; },
        [&](const PlanarImage& img, const PlanarImage&, const RenderOptions& o, const ProbeRenderer& r) {
            // Unbiased: the light's ΔΩ-weighted sum is its solid angle times L; the upper half sees
            // nothing but the light, so the aux emission is the colour there.
            const double up = weightedSum(img, 0, [](const glm::dvec3& d) { return std::max(0.0, d.y); });
            CHECK(up == Approx(L * Pi * 4 * formFactorCorner(1, 1, 1)).epsilon(0.01));
            ProbeRenderer::Aux aux;
            const PlanarImage same = r.renderWithAux({0, 1, 0}, 3, o, aux);
            CHECK(same.pixels == img.pixels);
            double worst = 0;
            for (int c = 0; c < 3; ++c)
                for (size_t px = 0; px < size_t(CW) * CH / 2; ++px)
                    worst = std::max(worst, double(std::fabs(img.plane(c)[px] - aux.emission.plane(c)[px])));
            CHECK(worst < 1e-5);
        });
    // Measured: 0.023 against 0.063.
    INFO("rel. L2 of the upper half at 4 spp: paths' emission " << e.before << ", 16 rays of its own "
                                                                << e.after);
    CHECK(e.after < 0.6 * e.before);
    const Scene quad = quadOverFloor(L);
    const EmbreeScene embree(quad);
    RenderOptions bad = options(CW, CH, 4, 0);
    bad.emissionSpp = -1;
    CHECK_THROWS_AS(ProbeRenderer(quad, embree).renderOne({0, 1, 0}, 3, bad), InputError);
}
