// The preview against answers known in advance: a probe at the shaded point read without a box
// is the truth; a mirror coat in an empty box room read through the room's box is the truth
// (box projection is exact on a box's faces); views of nothing are the sky; the GGX coat's
// weight is its directional albedo; the engine's blend shares sum to 1.
#include <cmath>

#include <catch2/catch.hpp>

#include "output/bake.hpp"
#include "preview/ggx.hpp"
#include "preview/image_diff.hpp"
#include "preview/lookup.hpp"
#include "preview/preview.hpp"
#include "preview/probe_sets.hpp"
#include "preview/view_render.hpp"
#include "render/embree_scene.hpp"
#include "render/path_tracer.hpp"
#include "scene/shapes.hpp"

using namespace pp;

namespace {

// An empty 6×3×4 m room, grey walls, two coloured point lights well away from the walls.
Scene boxRoom() {
    Scene s;
    s.name = "box_room";
    const uint32_t m = shapes::addMaterial(s, "wall", glm::vec3(0.6f));
    shapes::addBox(s, {0, 0, 0}, {6, 3, 4}, m, true);
    Light a;
    a.type = LightType::Point;
    a.position = {1.5f, 2.0f, 1.5f};
    a.intensity = {12, 6, 3};
    Light b = a;
    b.position = {4.5f, 1.8f, 2.8f};
    b.intensity = {3, 6, 12};
    s.lights = {a, b};
    return s;
}

RenderOptions traceOptions(int bounces) {
    RenderOptions o;
    o.bounces = bounces;
    o.seed = 3;
    return o;
}

EngineProbe probeAt(const ProbeRenderer& r, glm::vec3 p, ProjectionBox box, int w, int h, int spp,
                    const std::vector<float>& roughness) {
    RenderOptions o = traceOptions(1);
    o.width = w;
    o.height = h;
    o.spp = spp;
    EngineProbe e;
    e.position = p;
    e.box = box;
    e.map = EnvMap(r.renderOne(p, 11, o));
    for (float rough : roughness)
        e.prefiltered.push_back(prefilterGgx(e.map, alphaOf(rough), w, h, 64));
    return e;
}

double meanLum(const std::vector<float>& img) {
    const size_t plane = img.size() / 3;
    double s = 0;
    for (size_t k = 0; k < plane; ++k)
        s += 0.2126 * img[k] + 0.7152 * img[plane + k] + 0.0722 * img[2 * plane + k];
    return s / double(plane);
}

} // namespace

TEST_CASE("the coat's sample weight averages to GGX's directional albedo, 1 at normal incidence for a "
          "smooth coat",
          "[preview]") {
    const glm::vec3 n(0, 1, 0);
    for (float rough : {0.05f, 0.5f}) {
        double sum = 0;
        const int N = 4096;
        for (int k = 0; k < N; ++k) {
            const CoatSample c =
                sampleCoat(n, n, alphaOf(rough), (k + 0.5f) / N, std::fmod(k * 0.618034f, 1.0f));
            REQUIRE(c.weight >= 0.0f);
            REQUIRE(c.weight <= 1.0f);
            if (c.weight > 0) REQUIRE(glm::dot(c.l, n) > 0.0f);
            sum += c.weight;
        }
        // Smith's masking loses a little energy on a rough coat, none on a smooth one.
        if (rough < 0.1f)
            CHECK(sum / N == Approx(1.0).margin(0.002));
        else
            CHECK(sum / N < 0.99);
        CHECK(sum / N > 0.9);
    }
}

TEST_CASE("the engine lookup: the smallest box serves, Godot's blend shares sum to 1, no box reads plainly",
          "[preview]") {
    std::vector<EngineProbe> probes(2);
    probes[0].position = {1, 1, 1};
    probes[0].box = {{0, 0, 0}, {2, 2, 2}};
    probes[0].blendDistance = 0.5f;
    probes[1].position = {3, 1, 1};
    probes[1].box = {{0, 0, 0}, {6, 2, 2}};
    probes[1].blendDistance = 0.5f;
    const EngineLookup lookup(std::move(probes), nullptr);
    Serving s[MaxServing];
    REQUIRE(lookup.serve({1, 1, 1}, s) == 1); // deep in the small box
    CHECK(s[0].probe == 0);
    const int n = lookup.serve({1.9f, 1, 1}, s); // in the small box's blend margin
    REQUIRE(n == 2);
    CHECK(s[0].probe == 0);
    CHECK(s[0].weight + s[1].weight == Approx(1.0f));
    CHECK(s[0].weight < 0.5f);
    REQUIRE(lookup.serve({5, 1, 1}, s) == 1);
    CHECK(s[0].probe == 1);
    // A floor a float step below a fitted box's face is still in the box.
    REQUIRE(lookup.serve({1, -1e-6f, 1}, s) == 1);
    CHECK(s[0].probe == 0);
    CHECK(s[0].boxed);
    REQUIRE(lookup.serve({9, 1, 1}, s) == 1); // in no box: the nearest, plainly
    CHECK(s[0].probe == 1);
    CHECK_FALSE(s[0].boxed);
    // The corrected direction points from the probe at where the ray leaves the box.
    const glm::vec3 w = boxCorrected({1, 1, 1}, {{0, 0, 0}, {2, 2, 2}}, {0.5f, 1, 1}, {1, 0, 0});
    CHECK(w.x == Approx(1.0f));
}

TEST_CASE("a probe rendered at the camera's own shaded point, read without a box, gives the truth",
          "[preview]") {
    const Scene scene = boxRoom();
    const EmbreeScene embree(scene);
    const ProbeRenderer renderer(scene, embree);
    // A narrow camera on one floor point, so every pixel shades (nearly) the same point.
    Camera cam;
    cam.position = {3, 1.6f, 1.0f};
    const glm::vec3 x0(3.0f, 0.0f, 2.5f);
    cam.target = x0;
    ViewSettings vs;
    vs.width = 8;
    vs.height = 8;
    vs.spp = 32;
    vs.fovDeg = 0.2f;
    vs.roughness = {0.5f};
    vs.trace = traceOptions(1);
    // Its box lies far away: the shaded point is in no box and the probe is read plainly.
    std::vector<EngineProbe> probes{probeAt(renderer, x0 + glm::vec3(0, 2e-3f, 0),
                                            {{50, 50, 50}, {51, 51, 51}}, 128, 64, 32, vs.roughness)};
    const EngineLookup lookup(std::move(probes), &embree);
    const ViewImages v = renderView(renderer, embree, cam, {&lookup}, vs);
    const double truth = meanLum(v.truth[0]), read = meanLum(v.probes[0][0][size_t(LobeModel::Box)]);
    const double noise = truthNoise(v, 0, 8, vs.spp);
    INFO("truth " << truth << ", read " << read << ", noise " << noise);
    REQUIRE(truth > 0.0);
    REQUIRE(noise > 0.0);
    CHECK(std::fabs(read - truth) / truth < 3.0 * noise + 0.02);
}

TEST_CASE("a mirror coat in an empty box room, read through the room's box from one probe at its centre, "
          "is the truth within the noise",
          "[preview]") {
    const Scene scene = boxRoom();
    const EmbreeScene embree(scene);
    const ProbeRenderer renderer(scene, embree);
    ViewSettings vs;
    vs.width = 48;
    vs.height = 27;
    vs.spp = 16;
    vs.roughness = {0.02f};
    vs.trace = traceOptions(1);
    Camera cam;
    cam.position = {0.6f, 1.6f, 0.6f};
    cam.target = {5.4f, 0.8f, 3.4f};
    const ProjectionBox room{{0, 0, 0}, {6, 3, 4}};
    const glm::vec3 centre(3, 1.5f, 2);
    std::vector<EngineProbe> boxed{probeAt(renderer, centre, room, 512, 256, 16, vs.roughness)};
    // The same probe with no box around the room: read plainly, the parallax shows.
    std::vector<EngineProbe> plain{boxed[0]};
    plain[0].box = {{50, 50, 50}, {51, 51, 51}};
    const EngineLookup withBox(std::move(boxed), &embree), without(std::move(plain), &embree);
    const ViewImages v = renderView(renderer, embree, cam, {&withBox, &without}, vs);
    const int block = 3;
    const double noise = truthNoise(v, 0, block, vs.spp);
    const ImageError box = imageError(v, 0, 0, LobeModel::Box, 0.5f, 0.5f, block);
    const ImageError fixed = imageError(v, 0, 0, LobeModel::BoxFixed, 0.5f, 0.5f, block);
    const ImageError noBox = imageError(v, 0, 1, LobeModel::Box, 0.5f, 0.5f, block);
    INFO("noise " << noise << ", box " << box.reflectionL2 << ", box-fixed " << fixed.reflectionL2
                  << ", no box " << noBox.reflectionL2);
    REQUIRE(noise > 0.0);
    // The probe's own noise adds about as much again as the truth's.
    CHECK(box.reflectionL2 < 2.0 * noise);
    CHECK(fixed.reflectionL2 < 2.0 * noise);
    CHECK(noBox.reflectionL2 > 2.0 * box.reflectionL2);
}

TEST_CASE("a view with no surface in front of the camera is the sky in every image", "[preview]") {
    Scene scene;
    scene.name = "sky";
    scene.sky = {0.1f, 0.2f, 0.3f};
    const uint32_t m = shapes::addMaterial(scene, "floor", glm::vec3(0.5f));
    shapes::addBox(scene, {-1, -1, -5}, {1, 1, -4}, m, false); // behind the camera
    const EmbreeScene embree(scene);
    const ProbeRenderer renderer(scene, embree);
    ViewSettings vs;
    vs.width = 16;
    vs.height = 9;
    vs.spp = 2;
    vs.trace = traceOptions(1);
    Camera cam;
    cam.position = {0, 0, 0};
    cam.target = {0, 0.2f, 5};
    std::vector<EngineProbe> probes{
        probeAt(renderer, {0, 0, 0}, {{-1, -1, -1}, {1, 1, 1}}, 16, 8, 1, vs.roughness)};
    const EngineLookup lookup(std::move(probes), &embree);
    const ViewImages v = renderView(renderer, embree, cam, {&lookup}, vs);
    const size_t plane = size_t(vs.width) * vs.height;
    auto isSky = [&](const std::vector<float>& img) {
        for (int c = 0; c < 3; ++c)
            for (size_t k = 0; k < plane; ++k)
                if (std::fabs(img[c * plane + k] - scene.sky[c]) > 1e-6f) return false;
        return true;
    };
    CHECK(isSky(v.diffuse));
    for (size_t r = 0; r < vs.roughness.size(); ++r) {
        CHECK(isSky(v.truth[r]));
        CHECK(isSky(v.probes[0][r][0]));
        CHECK(isSky(v.probes[0][r][1]));
        CHECK(imageError(v, r, 0, LobeModel::BoxFixed, 0.5f, 0.5f, 4).heatMean == 0.0);
    }
    for (float s : v.surface)
        CHECK(s == 0.0f);
}

// Every set's maps are made alike (a baseline's probes have no EXR): a probe rendered for want of
// its EXR is the bake's own image of that point, bit for bit, with the bake's sampling (the suns
// apart, stratified pixels), not the features' plain render of it.
TEST_CASE("the preview bakes a probe without its EXR as place bakes it", "[preview]") {
    const Scene scene = boxRoom();
    const EmbreeScene embree(scene);
    const ProbeRenderer renderer(scene, embree);
    BakeSettings baking;
    baking.resolution = {32, 16};
    baking.spp = 4;
    baking.seed = 5;
    MapSettings settings;
    settings.bake = bakeRenderOptions(baking);
    settings.roughness = {0.3f};
    ProbeSetSpec set;
    set.name = "uniform";
    set.positions = {{2.0f, 1.5f, 2.0f}};
    set.boxes = {ProjectionBox{{0, 0, 0}, {6, 3, 4}}};
    set.blendDistances = {0.5f};
    set.baked = {std::filesystem::path()};
    size_t rendered = 0;
    const EngineLookup lookup = buildLookup(set, renderer, embree, settings, &rendered);
    CHECK(rendered == 1);
    const PlanarImage baked = bakeOne(renderer, settings.bake, nullptr, set.positions[0]);
    const EnvLevel& map = lookup.probes()[0].map.level(0);
    REQUIRE(map.width == 32);
    REQUIRE(map.height == 16);
    const size_t plane = size_t(32) * 16;
    size_t same = 0;
    for (size_t k = 0; k < plane; ++k)
        same +=
            map.texel[k] == glm::vec3(baked.pixels[k], baked.pixels[plane + k], baked.pixels[2 * plane + k]);
    CHECK(same == plane);
    // ... and not the plain render of the same point, seed and spp.
    RenderOptions plain = settings.bake;
    plain.sunsApart = plain.stratifyPixels = false;
    plain.emissionSpp = 0;
    const PlanarImage features = renderer.renderOne(set.positions[0], bakeProbeId(set.positions[0]), plain);
    CHECK(features.pixels != baked.pixels);
}
