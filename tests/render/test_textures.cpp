// Textured materials end to end: glTF written by our own writer, read back through assimp,
// sampled through OpenImageIO's TextureSystem in the path tracer; checked against float64
// answers (the texel's albedo under a point light), against the untextured renderer bit for
// bit, through cut-outs, and through the FFT distance the textures exist for.
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <catch2/catch.hpp>

#include "../fixture.hpp"
#include "core/errors.hpp"
#include "core/image.hpp"
#include "core/texture_io.hpp"
#include "features/features.hpp"
#include "match/distances.hpp"
#include "probe_math.hpp"
#include "render/embree_scene.hpp"
#include "render/path_tracer.hpp"
#include "scene/gltf_writer.hpp"
#include "scene/scene_loader.hpp"

using namespace pp;
using namespace pp::test;
namespace fs = std::filesystem;

namespace {

struct Dir {
    fs::path path;
    Dir() {
        static std::atomic<int> counter{0};
        path = fs::temp_directory_path() /
               ("pp_tex_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
        fs::create_directories(path);
    }
    ~Dir() {
        std::error_code ec;
        fs::remove_all(path, ec);
    }
    void write(const std::string& name, const std::string& text) const {
        std::ofstream(path / name, std::ios::binary) << text;
    }
};

/// A float RGB EXR texture (linear, no sRGB decode) of w x h from f(i, j).
template <typename F> void writeExrTexture(const fs::path& file, int w, int h, F f) {
    PlanarImage img{w, h, std::vector<float>(size_t(3) * w * h)};
    for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i)
            for (int c = 0; c < 3; ++c)
                img.plane(c)[j * w + i] = f(i, j, c);
    writeProbeExr(file, img);
}

std::vector<unsigned char> readBytes(const fs::path& file) {
    std::ifstream in(file, std::ios::binary);
    return std::vector<unsigned char>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

RenderOptions options(int w, int h, int spp, int bounces) {
    RenderOptions o;
    o.width = w;
    o.height = h;
    o.spp = spp;
    o.bounces = bounces;
    o.seed = 11;
    return o;
}

/// A scene file with one mesh shape and a point light at (0, 2, 0) of intensity I.
std::string sceneJson(const std::string& mesh, double intensity = 10.0) {
    return R"({"shapes": [{"type": "mesh", "file": ")" + mesh +
           R"("}], "lights": [{"type": "point", "position": [0, 2, 0], "intensity": [)" +
           std::to_string(intensity) + ", " + std::to_string(intensity) + ", " + std::to_string(intensity) +
           R"(]}], "grid": {"min": [0, 1, 0], "max": [0, 1, 0]}})";
}

/// A floor of 8 x 8 m at y = 0 facing up: texture s along +z, t along +x, uvScale repeats.
gltf::Quad floorQuad(int material, float uvScale = 1.0f, float half = 4.0f) {
    return {{-half, 0, -half}, {0, 0, 2 * half}, {2 * half, 0, 0}, {uvScale, uvScale}, material};
}

double srgbDecode(double c) {
    return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}

} // namespace

TEST_CASE("a point light over a textured floor: each pixel is the analytic radiance of its texels",
          "[render][textures]") {
    // A 4 x 4 sRGB PNG over 8 x 8 m (2 m texels): the expected albedo at a floor point is the
    // bilinear mix of the 8-bit codes around it (texel centres at (i + 0.5) / 4, repeating),
    // decoded from sRGB, computed here in float64 independently of OpenImageIO.
    Dir d;
    const int N = 4;
    std::vector<float> codes(N * N * 3);
    for (int j = 0; j < N; ++j)
        for (int i = 0; i < N; ++i)
            for (int c = 0; c < 3; ++c)
                codes[(j * N + i) * 3 + c] = float((37 * i + 71 * j + 53 * c) % 230 + 20);
    writeImage8((d.path / "tex.png").string(), N, N, 3, codes);
    gltf::Document doc;
    doc.images.push_back({"tex.png", {}});
    gltf::Material m;
    m.baseColorTexture.image = 0;
    doc.materials.push_back(m);
    doc.quads.push_back(floorQuad(0));
    d.write("floor.gltf", gltf::toGltf(doc));
    SceneWarnings warnings;
    const Scene s = loadSceneText(sceneJson("floor.gltf"), d.path, "textured.json", &warnings);
    CHECK(warnings.empty());
    REQUIRE(s.textures.size() == 1);
    const EmbreeScene embree(s);
    const ProbeRenderer r(s, embree);
    const glm::dvec3 p(0.3, 1.0, 0.2);
    const int W = 32, H = 16, spp = 64;
    const PlanarImage img = r.renderOne(glm::vec3(p), 3, options(W, H, spp, 0));
    auto albedo = [&](double x, double z, int c) {
        // s along +z, t along +x (floorQuad), texel centres at (k + 0.5) / N.
        const double fs = (z + 4.0) / 8.0 * N - 0.5, ft = (x + 4.0) / 8.0 * N - 0.5;
        const double i0 = std::floor(fs), j0 = std::floor(ft), a = fs - i0, b = ft - j0;
        auto code = [&](double i, double j) {
            const int ii = ((int(i) % N) + N) % N, jj = ((int(j) % N) + N) % N;
            return codes[(jj * N + ii) * 3 + c] / 255.0;
        };
        const double v = (1 - a) * (1 - b) * code(i0, j0) + a * (1 - b) * code(i0 + 1, j0) +
                         (1 - a) * b * code(i0, j0 + 1) + a * b * code(i0 + 1, j0 + 1);
        return 0.99 * srgbDecode(v); // the base colour factor 1, clamped to 0.99 as every file albedo
    };
    for (int c = 0; c < 3; ++c) {
        auto radiance = [&](const glm::dvec3& dir) {
            if (dir.y >= 0) return 0.0;
            const glm::dvec3 x = p + dir * (-p.y / dir.y);
            if (std::abs(x.x) > 4 || std::abs(x.z) > 4) return 0.0;
            const glm::dvec3 toLight = glm::dvec3(0, 2, 0) - x;
            const double r2 = glm::dot(toLight, toLight);
            return albedo(x.x, x.z, c) / Pi * 10.0 * (toLight.y / std::sqrt(r2)) / r2;
        };
        for (int j = H / 2 + 1; j < H; ++j)
            for (int i = 0; i < W; ++i) {
                const double expected = pixelAverage(i, j, W, H, radiance);
                const double second = pixelAverage(i, j, W, H, [&](const glm::dvec3& dir) {
                    const double f = radiance(dir);
                    return f * f;
                });
                const double sigma = std::sqrt(std::max(0.0, second - expected * expected) / spp);
                INFO("channel " << c << " pixel " << i << "," << j << " sigma " << sigma << " expected " << expected);
                REQUIRE(std::abs(img.plane(c)[j * W + i] - expected) <= 5 * sigma + 2e-3 * expected + 1e-6);
            }
    }
}

TEST_CASE("a uniform texture renders bit for bit as the untextured material", "[render][textures]") {
    Dir d;
    writeExrTexture(d.path / "one.exr", 8, 8, [](int, int, int) { return 1.0f; });
    for (bool emissive : {false, true}) {
        INFO((emissive ? "emissive" : "base colour"));
        gltf::Document plain, textured;
        gltf::Material m;
        m.baseColorFactor = glm::vec4(0.5f, 0.3f, 0.2f, 1.0f);
        if (emissive) m.emissiveFactor = glm::vec3(2.0f, 1.0f, 0.5f);
        plain.materials.push_back(m);
        textured.images.push_back({"one.exr", {}});
        (emissive ? m.emissiveTexture : m.baseColorTexture).image = 0;
        textured.materials.push_back(m);
        for (auto* doc : {&plain, &textured}) {
            doc->quads.push_back(floorQuad(0));
            doc->quads.push_back({{-4, 3, -4}, {8, 0, 0}, {0, 0, 8}, {1, 1}, 0}); // a ceiling facing down
        }
        d.write("plain.gltf", gltf::toGltf(plain));
        d.write("textured.gltf", gltf::toGltf(textured));
        const Scene a = loadSceneText(sceneJson("plain.gltf"), d.path, "plain.json");
        const Scene b = loadSceneText(sceneJson("textured.gltf"), d.path, "textured.json");
        REQUIRE(b.materials.back().textured());
        const EmbreeScene ea(a), eb(b);
        REQUIRE(eb.textured());
        const ProbeRenderer ra(a, ea), rb(b, eb);
        const PlanarImage ia = ra.renderOne({0.3f, 1.0f, 0.2f}, 4, options(32, 16, 8, 2));
        const PlanarImage ib = rb.renderOne({0.3f, 1.0f, 0.2f}, 4, options(32, 16, 8, 2));
        REQUIRE(ia.pixels.size() == ib.pixels.size());
        CHECK(std::memcmp(ia.pixels.data(), ib.pixels.data(), ia.pixels.size() * sizeof(float)) == 0);
    }
}

TEST_CASE("a .glb with its texture embedded renders as the .gltf with the texture file",
          "[render][textures]") {
    Dir d;
    std::vector<float> codes(16 * 16 * 3);
    for (size_t k = 0; k < codes.size(); ++k)
        codes[k] = float((k * 97) % 256);
    writeImage8((d.path / "noise.png").string(), 16, 16, 3, codes);
    gltf::Document doc;
    doc.images.push_back({"noise.png", readBytes(d.path / "noise.png")});
    gltf::Material m;
    m.baseColorTexture.image = 0;
    doc.materials.push_back(m);
    doc.quads.push_back(floorQuad(0, 3.0f));
    d.write("files.gltf", gltf::toGltf(doc));
    const std::vector<unsigned char> glb = gltf::toGlb(doc);
    std::ofstream(d.path / "embedded.glb", std::ios::binary)
        .write(reinterpret_cast<const char*>(glb.data()), glb.size());
    fs::remove(d.path / "noise.png"); // read by now; the .glb must not need the file
    SceneWarnings warnings;
    const Scene a = loadSceneText(sceneJson("embedded.glb"), d.path, "glb.json", &warnings);
    CHECK(warnings.empty());
    REQUIRE(a.textures.size() == 1);
    CHECK_FALSE(a.textures[0].bytes.empty());
    writeImage8((d.path / "noise.png").string(), 16, 16, 3, codes);
    const Scene b = loadSceneText(sceneJson("files.gltf"), d.path, "gltf.json");
    REQUIRE(b.textures.size() == 1);
    CHECK(b.textures[0].bytes.empty());
    const EmbreeScene ea(a), eb(b);
    const ProbeRenderer ra(a, ea), rb(b, eb);
    const PlanarImage ia = ra.renderOne({0.3f, 1.0f, 0.2f}, 4, options(32, 16, 4, 1));
    const PlanarImage ib = rb.renderOne({0.3f, 1.0f, 0.2f}, 4, options(32, 16, 4, 1));
    CHECK(std::memcmp(ia.pixels.data(), ib.pixels.data(), ia.pixels.size() * sizeof(float)) == 0);
}

TEST_CASE("cut-out texels let rays and light through; BLEND is read as MASK at 0.5", "[render][textures]") {
    Dir d;
    // RGBA: alpha 0 where i < 8 (the half at s < 0.5, i.e. z < 0 on the grate), 1 elsewhere.
    std::vector<float> px(16 * 16 * 4);
    for (int j = 0; j < 16; ++j)
        for (int i = 0; i < 16; ++i) {
            float* t = &px[(j * 16 + i) * 4];
            t[0] = t[1] = t[2] = 128;
            t[3] = i < 8 ? 0 : 255;
        }
    writeImage8((d.path / "grate.png").string(), 16, 16, 4, px);
    for (const char* mode : {"MASK", "BLEND"}) {
        INFO(mode);
        gltf::Document doc;
        doc.images.push_back({"grate.png", {}});
        gltf::Material floor, grate;
        grate.baseColorTexture = {0, 0, 33071};
        grate.alphaMode = mode;
        grate.alphaCutoff = 0.4f;
        doc.materials = {floor, grate};
        doc.quads.push_back(floorQuad(0));
        doc.quads.push_back({{-4, 1, -4}, {0, 0, 8}, {8, 0, 0}, {1, 1}, 1}); // the grate at y = 1, facing up
        d.write("grate.gltf", gltf::toGltf(doc));
        SceneWarnings warnings;
        const Scene s = loadSceneText(sceneJson("grate.gltf"), d.path, "grate.json", &warnings);
        CHECK(warnings.size() == (std::string(mode) == "BLEND" ? 1u : 0u));
        const EmbreeScene e(s);
        // Straight down through the cut-out half reaches the floor; through the solid half, the grate.
        const Hit open = e.intersect({0.5f, 2, -2}, {0, -1, 0});
        const Hit solid = e.intersect({0.5f, 2, 2}, {0, -1, 0});
        REQUIRE(open.valid());
        REQUIRE(solid.valid());
        CHECK(open.t == Approx(2.0f));
        CHECK(solid.t == Approx(1.0f));
        CHECK_FALSE(e.occluded({0.5f, 0.5f, -2}, {0, 1, 0}, 0, 1.4f));
        CHECK(e.occluded({0.5f, 0.5f, 2}, {0, 1, 0}, 0, 1.4f));
        // The light above reaches the floor under the open half only (direct light, no bounces).
        const ProbeRenderer r(s, e);
        const PlanarImage img = r.renderOne({0.3f, 0.5f, 0.2f}, 4, options(64, 32, 4, 0));
        double under = 0, shaded = 0;
        for (int j = 20; j < 32; ++j)
            for (int i = 0; i < 64; ++i) {
                const glm::dvec3 dir = pixelDirection(i, j, 64, 32);
                const double z = 0.2 + dir.z * (-0.5 / dir.y);
                if (z < -0.5) under += img.plane(0)[j * 64 + i];
                if (z > 0.9) shaded += img.plane(0)[j * 64 + i];
            }
        CHECK(under > 0.0);
        CHECK(shaded == 0.0);
    }
}

TEST_CASE("FFT distance: a checkered floor against a plain one of the same mean albedo is large",
          "[render][textures][device]") {
    // 16 x 16 linear EXR, 8-texel squares of 0.1 and 0.7, repeated every metre: 0.5 m checks.
    Dir d;
    writeExrTexture(d.path / "checker.exr", 16, 16,
                    [](int i, int j, int) { return ((i / 8) + (j / 8)) % 2 ? 0.7f : 0.1f; });
    writeExrTexture(d.path / "plain.exr", 16, 16, [](int, int, int) { return 0.4f; });
    auto probe = [&](const char* tex, float uvScale, glm::vec3 at) {
        gltf::Document doc;
        doc.images.push_back({tex, {}});
        gltf::Material m;
        m.baseColorTexture.image = 0;
        doc.materials.push_back(m);
        doc.quads.push_back(floorQuad(0, uvScale * 40.0f, 20.0f));
        d.write("floor.gltf", gltf::toGltf(doc));
        const Scene s = loadSceneText(sceneJson("floor.gltf", 40.0), d.path, "fft.json");
        const EmbreeScene e(s);
        const ProbeRenderer r(s, e);
        return r.renderOne(at, 1, options(128, 64, 16, 0));
    };
    const PlanarImage checker = probe("checker.exr", 1.0f, {0.1f, 0.6f, 0.1f});
    const PlanarImage plainA = probe("plain.exr", 1.0f, {0.1f, 0.6f, 0.1f});
    const PlanarImage plainB = probe("plain.exr", 1.0f, {0.35f, 0.6f, -0.2f});
    FeatureSettings fs;
    std::vector<float> batch;
    for (const PlanarImage* p : {&checker, &plainA, &plainB})
        batch.insert(batch.end(), p->pixels.begin(), p->pixels.end());
    FeatureSet f;
    f.settings = fs;
    f.resize(3);
    computeFeatures(test::device(), batch.data(), 3, 128, 64, f);
    const MatchSettings ms;
    const std::vector<float> w = fftWeights(fs.fftOrder, ms.fftWeightBase);
    const double dCheck = fftDistanceTwin(f.fftOf(0), f.fftOf(1), w);
    const double dPlain = fftDistanceTwin(f.fftOf(1), f.fftOf(2), w);
    WARN("FFT distance checkered-plain " << dCheck << ", plain-plain " << dPlain << " (tau_F " << ms.tauFft
                                         << ")");
    CHECK(dCheck > 4 * dPlain);
    // The float64 twin of the features agrees on the textured probe as on random ones.
    const FeatureTwin t = featuresTwin(checker.pixels.data(), 128, 64, fs);
    for (int c = 0; c < fs.fftCount(); ++c)
        CHECK(std::fabs(f.fftOf(0)[c] - t.fft[c]) < 2e-5);
}

TEST_CASE(
    "textures: missing ones are one warning naming each; --strict-textures, huge and NaN ones are errors",
    "[scene][textures]") {
    Dir d;
    gltf::Document doc;
    doc.images = {{"gone.png", {}}, {"also_gone.png", {}}};
    gltf::Material a, b;
    a.baseColorTexture.image = 0;
    b.emissiveTexture.image = 1;
    b.emissiveFactor = glm::vec3(1.0f);
    doc.materials = {a, b};
    doc.quads = {floorQuad(0), {{-4, 3, -4}, {8, 0, 0}, {0, 0, 8}, {1, 1}, 1}};
    d.write("missing.gltf", gltf::toGltf(doc));
    SceneWarnings warnings;
    const Scene s = loadSceneText(sceneJson("missing.gltf"), d.path, "missing.json", &warnings);
    REQUIRE(warnings.size() == 1);
    CHECK(warnings[0].find("gone.png") != std::string::npos);
    CHECK(warnings[0].find("also_gone.png") != std::string::npos);
    CHECK(s.textures.empty());
    CHECK_FALSE(s.materials[0].textured()); // the factor colour is used
    CHECK_THROWS_AS(requireTextures(s), InputError);
    CHECK_THROWS_WITH(requireTextures(s), Catch::Contains("also_gone.png"));

    // NaN in a float texture: refused, naming the texture.
    writeExrTexture(d.path / "gone.png.exr", 4, 4, [](int i, int, int) { return i == 2 ? NAN : 0.5f; });
    doc.images = {{"gone.png.exr", {}}};
    doc.materials = {a};
    doc.quads = {floorQuad(0)};
    d.write("nan.gltf", gltf::toGltf(doc));
    CHECK_THROWS_WITH(loadSceneText(sceneJson("nan.gltf"), d.path, "nan.json"), Catch::Contains("NaN"));

    // A PNG whose header claims 100000 x 100000: refused from the header, before any pixel.
    std::vector<unsigned char> png = readBytes([&] {
        writeImage8((d.path / "small.png").string(), 2, 2, 3, std::vector<float>(12, 100.0f));
        return d.path / "small.png";
    }());
    REQUIRE(png.size() > 33);
    auto be32 = [&](size_t at, uint32_t v) {
        for (int k = 0; k < 4; ++k)
            png[at + k] = (unsigned char)(v >> (24 - 8 * k));
    };
    be32(16, 100000);
    be32(20, 100000);
    uint32_t crc = 0xffffffffu; // the IHDR chunk's CRC over its type and data (bytes 12..28)
    for (size_t k = 12; k < 29; ++k) {
        crc ^= png[k];
        for (int b = 0; b < 8; ++b)
            crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
    }
    be32(29, ~crc);
    std::ofstream(d.path / "huge.png", std::ios::binary)
        .write(reinterpret_cast<const char*>(png.data()), png.size());
    doc.images = {{"huge.png", {}}};
    d.write("huge.gltf", gltf::toGltf(doc));
    CHECK_THROWS_WITH(loadSceneText(sceneJson("huge.gltf"), d.path, "huge.json"),
                      Catch::Contains("100000x100000"));
}
