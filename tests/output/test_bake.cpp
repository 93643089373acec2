// The bake (output/bake.hpp) and its denoiser (core/denoiser.hpp): the first hit's auxiliary
// images, the checks on a denoised image (closer to a converged render, per-face means kept, no
// NaN or negative pixel), the settings of the scene and the command line, and a run without the
// library. The cases that need Open Image Denoise require it when scripts/setup installed it into
// the build tree, and skip with a message otherwise.
#include <algorithm>
#include <cmath>
#include <filesystem>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "../cli/cli_run.hpp"
#include "../fixture.hpp"
#include "core/denoiser.hpp"
#include "core/errors.hpp"
#include "output/bake.hpp"
#include "render/embree_scene.hpp"
#include "render/path_tracer.hpp"
#include "scene/scene_loader.hpp"

using namespace pp;
namespace fs = std::filesystem;

namespace {

// A 4 m cube lit by a ceiling quad; its +X wall is red and its −Z wall blue (solid boxes against
// them), the rest grey.
const char* kRoom = R"({
  "name": "bake_room",
  "materials": {"grey": {"albedo": [0.6, 0.6, 0.6]}, "red": {"albedo": [0.8, 0.1, 0.1]},
                "blue": {"albedo": [0.1, 0.1, 0.8]}},
  "shapes": [{"type": "room", "min": [0, 0, 0], "max": [4, 3, 4], "material": "grey"},
             {"type": "box", "min": [3.9, 0, 0], "max": [4, 3, 4], "material": "red"},
             {"type": "box", "min": [0, 0, 0], "max": [4, 3, 0.1], "material": "blue"}],
  "lights": [{"type": "quad", "corner": [1.5, 2.99, 1.5], "u": [1, 0, 0], "v": [0, 0, 1],
              "radiance": [20, 20, 20]}],
  "render": {"resolution": [64, 32], "spp": 2, "bounces": 1, "seed": 1}
})";

const glm::vec3 kCentre(2.0f, 1.5f, 2.0f);

struct TestRoom {
    Scene scene = loadSceneText(kRoom, fs::temp_directory_path(), "bake_room.json");
    EmbreeScene embree{scene};
    ProbeRenderer renderer{scene, embree};
    RenderOptions options(int spp) const {
        RenderOptions o = renderOptionsFrom(scene.render);
        o.spp = spp;
        return o;
    }
};

// The library when scripts/setup installed it into this build tree (then it must load), else null
// with a message.
const Denoiser* requiredDenoiser() {
    std::string why;
    const Denoiser* d = Denoiser::get(&why);
    const bool installed = fs::exists(fs::path(PROBEPLACE_BUILD_DIR) / "oidn" / "pyoidn" / "oidn" / "lib" /
                                      "libOpenImageDenoise.so.2");
    if (!d && installed) FAIL("scripts/setup installed Open Image Denoise, but it does not load: " << why);
    if (!d) WARN("skipped: no Open Image Denoise (" << why << "); run scripts/setup");
    return d;
}

size_t badPixels(const PlanarImage& img) {
    return size_t(std::count_if(img.pixels.begin(), img.pixels.end(),
                                [](float v) { return !std::isfinite(v) || v < 0.0f; }));
}

} // namespace

TEST_CASE("the first hit's albedo and normal come with the colour and leave its bits alone",
          "[output][bake]") {
    const TestRoom room;
    const RenderOptions o = room.options(2);
    ProbeRenderer::Aux aux;
    const PlanarImage withAux = room.renderer.renderWithAux(kCentre, 7, o, aux);
    CHECK(withAux.pixels == room.renderer.renderOne(kCentre, 7, o).pixels);
    REQUIRE(aux.albedo.width == 64);
    REQUIRE(aux.normal.height == 32);
    // Column 0 of the middle rows looks along +X at the red wall; column 16 along +Z at the grey
    // one, column 48 along −Z at the blue one (docs/design.md#conventions).
    auto at = [](const PlanarImage& img, int i, int j) {
        const size_t px = size_t(j) * img.width + i;
        return glm::vec3(img.plane(0)[px], img.plane(1)[px], img.plane(2)[px]);
    };
    for (int j : {15, 16}) {
        CHECK(glm::length(at(aux.albedo, 0, j) - glm::vec3(0.8f, 0.1f, 0.1f)) < 1e-5f);
        CHECK(glm::length(at(aux.normal, 0, j) - glm::vec3(-1, 0, 0)) < 1e-5f);
        CHECK(glm::length(at(aux.albedo, 16, j) - glm::vec3(0.6f)) < 1e-5f);
        CHECK(glm::length(at(aux.normal, 16, j) - glm::vec3(0, 0, -1)) < 1e-5f);
        CHECK(glm::length(at(aux.albedo, 48, j) - glm::vec3(0.1f, 0.1f, 0.8f)) < 1e-5f);
        CHECK(glm::length(at(aux.normal, 48, j) - glm::vec3(0, 0, 1)) < 1e-5f);
    }
    // Straight up, the lamp: its colour scaled to a largest component of 1, its normal facing down.
    CHECK(glm::length(at(aux.albedo, 0, 0) - glm::vec3(1.0f)) < 1e-5f);
    CHECK(glm::length(at(aux.normal, 0, 0) - glm::vec3(0, -1, 0)) < 1e-5f);
}

TEST_CASE("the cube-face means and the relative L2 of the bake's checks", "[output][bake]") {
    // A map that is c_f on face f: each face's mean is c_f, and the relative L2 of 1.1x is 0.1.
    PlanarImage img{64, 32, std::vector<float>(3 * 64 * 32)};
    for (int j = 0; j < 32; ++j)
        for (int i = 0; i < 64; ++i) {
            const double th = M_PI * (j + 0.5) / 32, ph = 2 * M_PI * (i + 0.5) / 64;
            const glm::dvec3 d(std::sin(th) * std::cos(ph), std::cos(th), std::sin(th) * std::sin(ph));
            const glm::dvec3 a = glm::abs(d);
            const int axis = a.x >= a.y && a.x >= a.z ? 0 : a.y >= a.z ? 1 : 2;
            const int face = 2 * axis + (d[axis] < 0);
            for (int c = 0; c < 3; ++c)
                img.plane(c)[j * 64 + i] = float(face + 1 + c);
        }
    const auto means = cubeFaceMeans(img);
    for (int f = 0; f < 6; ++f)
        CHECK(means[size_t(f)].x == Approx(f + 1).epsilon(1e-12));
    PlanarImage brighter = img;
    for (float& v : brighter.pixels)
        v *= 1.1f;
    CHECK(relativeL2(brighter.pixels.data(), img.pixels.data(), 64, 32) == Approx(0.1).epsilon(1e-5));
    CHECK(relativeL2(img.pixels.data(), img.pixels.data(), 64, 32) == 0.0);
}

TEST_CASE("denoising brings a noisy probe of a smooth room closer to a converged one",
          "[output][bake][denoise]") {
    const Denoiser* denoiser = requiredDenoiser();
    if (!denoiser) return;
    const TestRoom room;
    // The reference: 1024 spp, another seed than the noisy image's.
    const PlanarImage reference = room.renderer.renderOne(kCentre, 1, room.options(1024));
    ProbeRenderer::Aux aux;
    const PlanarImage noisy = room.renderer.renderWithAux(kCentre, 2, room.options(2), aux);
    PlanarImage denoised = noisy;
    denoiser->denoise(denoised, &aux.albedo, &aux.normal);
    const double before = relativeL2(noisy.pixels.data(), reference.pixels.data(), 64, 32);
    const double after = relativeL2(denoised.pixels.data(), reference.pixels.data(), 64, 32);
    INFO("relative L2 to 1024 spp: noisy " << before << ", denoised " << after);
    CHECK(after < 0.8 * before); // 0.68x on this build; OIDN differs in the last bits between CPUs
    CHECK(badPixels(denoised) == 0);
}

TEST_CASE("a denoised converged probe keeps each cube face's mean radiance within 1 %",
          "[output][bake][denoise]") {
    const Denoiser* denoiser = requiredDenoiser();
    if (!denoiser) return;
    const TestRoom room;
    ProbeRenderer::Aux aux;
    const PlanarImage converged = room.renderer.renderWithAux(kCentre, 3, room.options(256), aux);
    PlanarImage denoised = converged;
    denoiser->denoise(denoised, &aux.albedo, &aux.normal);
    CHECK(badPixels(denoised) == 0);
    const auto a = cubeFaceMeans(converged), b = cubeFaceMeans(denoised);
    for (size_t f = 0; f < 6; ++f)
        for (int c = 0; c < 3; ++c) {
            INFO("face " << f << " channel " << c << ": " << a[f][c] << " -> " << b[f][c]);
            CHECK(std::fabs(b[f][c] - a[f][c]) <= 0.01 * a[f][c]);
        }
    // The seam at φ = 0 is denoised like any column: its two sides stay as alike as in the input.
    auto seam = [](const PlanarImage& img) {
        double d = 0;
        for (int c = 0; c < 3; ++c)
            for (int j = 0; j < img.height; ++j)
                d += std::fabs(img.plane(c)[j * img.width] - img.plane(c)[j * img.width + img.width - 1]);
        return d;
    };
    CHECK(seam(denoised) <= 1.5 * seam(converged));
}

TEST_CASE("the denoiser's loader names the file it could not load", "[output][bake]") {
    std::string why;
    CHECK(Denoiser::load("/nonexistent/libOpenImageDenoise.so.2", &why) == nullptr);
    CHECK(why.find("/nonexistent/libOpenImageDenoise.so.2") != std::string::npos);
    CHECK(why.find("cannot load Intel Open Image Denoise") != std::string::npos);
    std::vector<Skipped> skipped;
    CHECK(bakeDenoiser(DenoiseMode::Off, skipped) == nullptr);
    REQUIRE(skipped.size() == 1);
    CHECK(skipped[0].why == "--denoise off");
    CHECK(denoiseModeFrom("auto") == DenoiseMode::Auto);
    CHECK_FALSE(denoiseModeFrom("yes"));
}

TEST_CASE("render.bake_spp and render.bake_bounces set the bake and are checked", "[output][bake]") {
    std::string text = kRoom;
    const std::string at = R"("seed": 1})";
    REQUIRE(text.find(at) != std::string::npos);
    auto with = [&](const std::string& fields) {
        std::string t = text;
        t.replace(t.find(at), at.size(), R"("seed": 1, )" + fields + "}");
        return loadSceneText(t, fs::temp_directory_path(), "bake_room.json");
    };
    const BakeSettings defaults = bakeSettingsFrom(with(R"("bake_spp": 4)").render);
    CHECK(defaults.spp == 4);
    CHECK(defaults.bounces == 1); // render.bounces
    const BakeSettings b = bakeSettingsFrom(with(R"("bake_spp": 16, "bake_bounces": 3)").render);
    CHECK(b.spp == 16);
    CHECK(b.bounces == 3);
    CHECK(bakeSettingsFrom(loadSceneText(kRoom, fs::temp_directory_path(), "r.json").render).spp ==
          RenderSettings::kDefaultBakeSpp);
    try {
        with(R"("bake_spp": 0)");
        FAIL("bake_spp 0 was accepted");
    } catch (const InputError& e) {
        CHECK(std::string(e.what()).find("render.bake_spp") != std::string::npos);
    }
    CHECK_THROWS_AS(with(R"("bake_bounces": -1)"), InputError);
}

TEST_CASE("place without the denoiser bakes and says why and --denoise on refuses to start", "[cli][bake]") {
    const test::TempDir dir("pp_bake_cli_");
    const std::string scene = "'" PROBEPLACE_SOURCE_DIR "/scenes/two_rooms.json'";
    const std::string small =
        " --resolution 8x4 --spp 1 --no-refine --no-lloyd --no-cache --bake-resolution 16x8";
    const std::string absent = "PROBEPLACE_OIDN=/nonexistent/oidn PROBEPLACE_KERNEL_CACHE=off";
    {
        const test::CliResult r = test::runCli(
            "place " + scene + small + " --denoise on -o '" + (dir.path / "on").string() + "'", absent);
        INFO(r.output);
        CHECK(r.exitCode == 2);
        CHECK(r.output.find("/nonexistent/oidn") != std::string::npos);
        CHECK(r.output.find("scripts/setup") != std::string::npos);
        CHECK_FALSE(fs::exists(dir.path / "on" / "probes.json"));
    }
    const test::CliResult r = test::runCli(
        "place " + scene + small + " --bake-spp 3 -o '" + (dir.path / "auto").string() + "'", absent);
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    CHECK(r.output.find("skipped: denoising: /nonexistent/oidn") != std::string::npos);
    const auto j = nlohmann::json::parse(test::readText(dir.path / "auto" / "probes.json"));
    CHECK(j["parameters"]["bake_spp"] == "3");
    CHECK(j["parameters"]["bake_bounces"] == "1");
    CHECK(j["parameters"]["denoise"] == "auto");
    CHECK(j["parameters"]["denoiser"] == "none");
    bool said = false;
    for (const auto& s : j["skipped"])
        said |= s["what"] == "denoising" &&
                s["why"].get<std::string>().find("scripts/setup") != std::string::npos;
    CHECK(said);
    CHECK(fs::exists(dir.path / "auto" / "probes" / "000.exr"));
    CHECK(fs::exists(dir.path / "auto" / "report" / "probe-000.png"));
    CHECK(test::readText(dir.path / "auto" / "report.html").find("<img src=\"report/probe-000.png\"") !=
          std::string::npos);

    // With the library (where setup installed it) the same run denoises, and says with what.
    if (!requiredDenoiser()) return;
    const test::CliResult on =
        test::runCli("place " + scene + small + " --denoise on -o '" + (dir.path / "with").string() + "'",
                     "PROBEPLACE_KERNEL_CACHE=off");
    INFO(on.output);
    REQUIRE(on.exitCode == 0);
    const auto k = nlohmann::json::parse(test::readText(dir.path / "with" / "probes.json"));
    CHECK(k["parameters"]["denoiser"] == "Open Image Denoise 2.5.1"); // the wheel scripts/setup pins
    for (const auto& s : k["skipped"])
        CHECK(s["what"] != "denoising");
}

TEST_CASE("keepLowFrequencies gives each cell back the render's sum, whatever the filter took", "[bake]") {
    // A smooth environment with a few bright samples (what a few-spp render holds), and a
    // "denoised" image that lost 20 % of the energy in its left half and 5 % elsewhere.
    const int W = 128, H = 64, rows = 4, cols = 8;
    PlanarImage noisy{W, H, std::vector<float>(size_t(3) * W * H)}, denoised = noisy;
    uint32_t state = 12345;
    for (int c = 0; c < 3; ++c)
        for (int j = 0; j < H; ++j)
            for (int i = 0; i < W; ++i) {
                const size_t px = size_t(c) * W * H + size_t(j) * W + i;
                const float smooth = 1.0f + 0.5f * std::sin(0.1f * float(i)) + 0.01f * float(c + j);
                state = state * 1664525u + 1013904223u;
                noisy.pixels[px] = smooth * ((state >> 24) == 0 ? 40.0f : 1.0f);
                denoised.pixels[px] = smooth * (i < W / 2 ? 0.8f : 0.95f);
            }
    keepLowFrequencies(denoised, noisy, rows);
    // Per cell and channel, the ΔΩ-weighted sums of both.
    for (int c = 0; c < 3; ++c)
        for (int cj = 0; cj < rows; ++cj)
            for (int ci = 0; ci < cols; ++ci) {
                double a = 0, b = 0;
                for (int j = cj * H / rows; j < (cj + 1) * H / rows; ++j) {
                    const double dOmega = std::cos(M_PI * j / H) - std::cos(M_PI * (j + 1) / H);
                    for (int i = ci * W / cols; i < (ci + 1) * W / cols; ++i) {
                        const size_t px = size_t(c) * W * H + size_t(j) * W + i;
                        REQUIRE(std::isfinite(denoised.pixels[px]));
                        CHECK(denoised.pixels[px] >= 0.0f);
                        a += dOmega * denoised.pixels[px];
                        b += dOmega * noisy.pixels[px];
                    }
                }
                INFO("channel " << c << " cell " << ci << "," << cj);
                CHECK(a == Approx(b).epsilon(0.01));
            }
}
