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
#include <nlohmann/json.hpp>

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
                INFO("channel " << c << " pixel " << i << "," << j << " sigma " << sigma << " expected "
                                << expected);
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

TEST_CASE("texture lookups in memory filter as OpenImageIO's TextureSystem does, in every wrap mode",
          "[render][textures]") {
    // Non-square and odd-sized, so that every wrap rule and both axes are exercised; 8-bit (held as
    // bytes) and float (held as floats) alike, against the TextureSystem on the same file.
    Dir d;
    const int W = 7, H = 5;
    std::vector<float> codes(W * H * 4);
    for (size_t k = 0; k < codes.size(); ++k)
        codes[k] = float((k * 131 + 17) % 256);
    writeImage8((d.path / "rgba.png").string(), W, H, 4, codes);
    writeExrTexture(d.path / "lin.exr", W, H,
                    [](int i, int j, int c) { return 0.1f * i + 0.37f * j + 0.05f * c; });
    for (const char* name : {"rgba.png", "lin.exr"}) {
        const std::string file = (d.path / name).string();
        TextureLookup mine;
        TextureSystemLookup oiio;
        const int a = mine.add(file, nullptr), b = oiio.add(file, nullptr);
        REQUIRE(mine.levels(a) == 3); // 7x5, 3x2, 1x1
        CHECK_FALSE(mine.uniform(a));
        uint64_t z = 12345;
        for (int k = 0; k < 2000; ++k) {
            z = z * 6364136223846793005ull + 1442695040888963407ull;
            const glm::vec2 uv(float(z >> 40) * 0x1p-24f * 5.0f - 2.0f,
                               float((z >> 16) & 0xffffff) * 0x1p-24f * 5.0f - 2.0f);
            for (int ws = 0; ws < 3; ++ws)
                for (int wt = 0; wt < 3; ++wt) {
                    const glm::vec4 x = mine.sample(a, uv, 0.0f, ws, wt),
                                    y = oiio.sample(b, uv, 0.0f, ws, wt);
                    INFO(name << " uv " << uv.x << "," << uv.y << " wrap " << ws << "," << wt);
                    for (int c = 0; c < 4; ++c)
                        REQUIRE(std::abs(x[c] - y[c]) < 2e-5f * (1.0f + std::abs(y[c])));
                }
        }
    }
}

TEST_CASE("mip levels are 2x2 means made by OpenImageIO, and the footprint picks the level",
          "[render][textures]") {
    Dir d;
    const int N = 8;
    auto value = [](int i, int j, int c) { return float((i * 7 + j * 13 + c * 5) % 11) / 10.0f; };
    writeExrTexture(d.path / "t.exr", N, N, value);
    writeExrTexture(d.path / "flat.exr", N, N, [](int, int, int c) { return 0.25f + 0.25f * c; });
    TextureLookup t;
    const int id = t.add((d.path / "t.exr").string(), nullptr);
    REQUIRE(t.levels(id) == 4); // 8, 4, 2, 1
    // A footprint of two texels of 8 is level 1 exactly: at a level-1 texel centre, the mean of
    // the four level-0 texels under it.
    for (int j = 0; j < N / 2; ++j)
        for (int i = 0; i < N / 2; ++i) {
            const glm::vec2 uv((i + 0.5f) / (N / 2), (j + 0.5f) / (N / 2));
            const glm::vec4 v = t.sample(id, uv, 2.0f / N, 1, 1);
            for (int c = 0; c < 3; ++c) {
                const double mean = (value(2 * i, 2 * j, c) + value(2 * i + 1, 2 * j, c) +
                                     value(2 * i, 2 * j + 1, c) + value(2 * i + 1, 2 * j + 1, c)) /
                                    4.0;
                REQUIRE(std::abs(v[c] - mean) < 1e-5);
            }
        }
    // A footprint wider than the texture: the mean of every texel; none: the texel itself.
    for (int c = 0; c < 3; ++c) {
        double mean = 0;
        for (int j = 0; j < N; ++j)
            for (int i = 0; i < N; ++i)
                mean += value(i, j, c) / double(N * N);
        CHECK(std::abs(t.sample(id, {0.3f, 0.6f}, 4.0f, 0, 0)[c] - mean) < 1e-5);
        CHECK(std::abs(t.sample(id, {2.5f / N, 5.5f / N}, 0.0f, 0, 0)[c] - value(2, 5, c)) < 1e-6);
    }
    // Halfway between levels 0 and 1 (lod 0.5): the mean of the two levels' lookups.
    const glm::vec2 uv(0.3f, 0.45f);
    const glm::vec4 half = t.sample(id, uv, std::sqrt(2.0f) / N, 0, 0);
    const glm::vec4 l0 = t.sample(id, uv, 0.0f, 0, 0), l1 = t.sample(id, uv, 2.0f / N, 0, 0);
    for (int c = 0; c < 3; ++c)
        CHECK(std::abs(half[c] - 0.5f * (l0[c] + l1[c])) < 1e-5);
    // A uniform texture is found so and returns its texel without a fetch.
    const int flat = t.add((d.path / "flat.exr").string(), nullptr);
    CHECK(t.uniform(flat));
    CHECK(t.sample(flat, {0.7f, 0.1f}, 0.0f, 0, 0) == glm::vec4(0.25f, 0.5f, 0.75f, 1.0f));
}

TEST_CASE("far texels are filtered: a fine checker floor at 1 spp is nearly its mean far away",
          "[render][textures]") {
    // 1 cm checks of 0.1 and 0.7 on a 40 m floor, seen from 1 m up: near the horizon a pixel covers
    // thousands of checks. Unfiltered, each 1-spp pixel is 0.1 or 0.7 at random; filtered over the
    // sample's footprint it is close to the mean.
    Dir d;
    writeExrTexture(d.path / "fine.exr", 16, 16,
                    [](int i, int j, int) { return ((i / 8) + (j / 8)) % 2 ? 0.7f : 0.1f; });
    gltf::Document doc;
    doc.images.push_back({"fine.exr", {}});
    gltf::Material m;
    m.baseColorTexture.image = 0;
    doc.materials.push_back(m);
    doc.quads.push_back(floorQuad(0, 2000.0f, 20.0f)); // 2000 repeats over 40 m: 2 cm per repeat
    d.write("floor.gltf", gltf::toGltf(doc));
    const Scene s = loadSceneText(
        R"({"shapes": [{"type": "mesh", "file": "floor.gltf"}], "sky": {"radiance": [1, 1, 1]},
            "grid": {"min": [0, 1, 0], "max": [0, 1, 0]}})",
        d.path, "fine.json");
    const EmbreeScene e(s);
    const ProbeRenderer r(s, e);
    const int W = 128, H = 64;
    const PlanarImage img = r.renderOne({0.0f, 1.0f, 0.0f}, 1, options(W, H, 1, 0));
    // Rows 34..40 look 7 to 23 degrees below the horizon, 8 to 2.6 m away: checks far below a pixel.
    double sum = 0, sum2 = 0;
    int n = 0;
    for (int j = 34; j <= 40; ++j)
        for (int i = 0; i < W; ++i) {
            // Direct sky light of a floor under a uniform sky of 1: the albedo itself (times 0.99 clamping).
            const double a = img.plane(1)[j * W + i];
            sum += a;
            sum2 += a * a;
            ++n;
        }
    const double mean = sum / n, sd = std::sqrt(std::max(0.0, sum2 / n - mean * mean));
    INFO("mean " << mean << " sd " << sd);
    CHECK(std::abs(mean - 0.4 * 0.99) < 0.03);
    CHECK(sd < 0.1); // unfiltered: about 0.3 (a coin flip between 0.1 and 0.7)
}

namespace {

/// A closed 6 x 3 x 6 m room of glTF quads: a checkered floor, a striped wall, plain walls and
/// ceiling, a panel with an emissive texture, lit by a quad light under the ceiling. Returns the
/// scene file.
fs::path writeTexturedRoom(const Dir& d) {
    auto code = [](double linear) { return float(std::round(255.0 * std::pow(linear, 1.0 / 2.2))); };
    const int N = 32;
    std::vector<float> checker(N * N * 3), stripes(N * N * 3), panel(N * N * 3);
    for (int j = 0; j < N; ++j)
        for (int i = 0; i < N; ++i)
            for (int c = 0; c < 3; ++c) {
                const size_t k = (size_t(j) * N + i) * 3 + c;
                checker[k] = code(((i / 8) + (j / 8)) % 2 ? 0.05 : 0.8);
                stripes[k] = code((i / 4) % 2 ? (c == 0 ? 0.7 : 0.2) : (c == 2 ? 0.6 : 0.15));
                panel[k] = code((j / 8) % 2 ? 0.0 : (c == (j / 16) % 3 ? 1.0 : 0.1));
            }
    writeImage8((d.path / "checker.png").string(), N, N, 3, checker);
    writeImage8((d.path / "stripes.png").string(), N, N, 3, stripes);
    writeImage8((d.path / "panel.png").string(), N, N, 3, panel);
    gltf::Document doc;
    doc.images = {{"checker.png", {}}, {"stripes.png", {}}, {"panel.png", {}}};
    gltf::Material floor, striped, plain, blue, lamp;
    floor.baseColorTexture.image = 0;
    striped.baseColorTexture.image = 1;
    plain.baseColorFactor = glm::vec4(0.6f, 0.6f, 0.6f, 1.0f);
    blue.baseColorFactor = glm::vec4(0.3f, 0.5f, 0.6f, 1.0f);
    lamp.baseColorFactor = glm::vec4(0.05f, 0.05f, 0.05f, 1.0f);
    lamp.emissiveFactor = glm::vec3(1.0f);
    lamp.emissiveTexture.image = 2;
    doc.materials = {floor, striped, plain, blue, lamp};
    doc.quads = {{{-3, 0, -3}, {0, 0, 6}, {6, 0, 0}, {3, 3}, 0},        // floor, up
                 {{-3, 3, -3}, {6, 0, 0}, {0, 0, 6}, {1, 1}, 2},        // ceiling, down
                 {{-3, 0, -3}, {0, 3, 0}, {0, 0, 6}, {1, 2}, 1},        // x = -3, striped
                 {{3, 0, -3}, {0, 0, 6}, {0, 3, 0}, {1, 1}, 2},         // x = +3
                 {{-3, 0, -3}, {6, 0, 0}, {0, 3, 0}, {1, 1}, 3},        // z = -3, blue
                 {{-3, 0, 3}, {0, 3, 0}, {6, 0, 0}, {1, 1}, 2},         // z = +3
                 {{-1, 1, 2.99f}, {0, 0.8f, 0}, {2, 0, 0}, {1, 1}, 4}}; // the emissive panel, facing -z
    d.write("room.gltf", gltf::toGltf(doc));
    d.write("room.json", R"({"shapes": [{"type": "mesh", "file": "room.gltf"}],
        "lights": [{"type": "quad", "corner": [-0.5, 2.99, -0.5], "u": [1, 0, 0], "v": [0, 0, 1],
                    "radiance": [8, 8, 8]}],
        "grid": {"min": [0, 1, 0], "max": [0, 1, 0]}})");
    return d.path / "room.json";
}

} // namespace

TEST_CASE("a textured room agrees with Blender Cycles, an independent renderer, on the same files",
          "[render][textures][blender]") {
    // tools/cycles_probe.py renders the same glTF room (read by Blender's own importer) with Cycles
    // at the same position, mapping, bounces and light units; the probes must agree per pixel
    // within the noise of 256 samples of each (a median of 4.6 %, halving at 1024 spp), and in
    // their mean luminance within 3 %.
    if (std::system("command -v blender > /dev/null 2>&1") != 0) {
        WARN("skipped: no blender on PATH (Debian's blender package runs tools/cycles_probe.py)");
        return;
    }
    Dir d;
    const fs::path scene = writeTexturedRoom(d);
    const Scene s = loadScene(scene);
    const EmbreeScene e(s);
    const ProbeRenderer r(s, e);
    const glm::vec3 at(0.4f, 1.3f, -0.6f);
    // PROBEPLACE_CYCLES_SPP raises the samples of both (docs/renderer.md quotes 256 and 1024).
    const char* env = std::getenv("PROBEPLACE_CYCLES_SPP");
    const int W = 64, H = 32, spp = env ? std::max(1, std::atoi(env)) : 256, bounces = 1;
    writeProbeExr(d.path / "ours.exr", r.renderOne(at, 1, options(W, H, spp, bounces)));
    const fs::path script = fs::path(PROBEPLACE_SOURCE_DIR) / "tools" / "cycles_probe.py";
    const std::string cmd =
        "cd '" + d.path.string() + "' && timeout 300 blender -b --factory-startup --python '" +
        script.string() + "' -- room.json --at 0.4,1.3,-0.6 --resolution " + std::to_string(W) + "x" +
        std::to_string(H) + " --spp " + std::to_string(spp) + " --bounces " + std::to_string(bounces) +
        " -o cycles.exr --compare ours.exr --json compare.json > blender.log 2>&1";
    const int rc = std::system(cmd.c_str());
    std::ifstream log(d.path / "blender.log");
    const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
    INFO(text.substr(text.size() > 3000 ? text.size() - 3000 : 0));
    REQUIRE(rc == 0);
    std::ifstream in(d.path / "compare.json");
    const nlohmann::json j = nlohmann::json::parse(in);
    WARN("ours against Cycles, 64x32 at "
         << spp << " spp each, 1 bounce: median relative error " << j["median_rel_error"] << ", p95 "
         << j["p95_rel_error"] << " over " << j["pixels"] << " pixels; mean luminance ours / Cycles "
         << j["mean_ratio"]);
    CHECK(j["pixels"].get<int>() > W * H * 9 / 10);
    CHECK(std::abs(j["mean_ratio"].get<double>() - 1.0) < 0.03);
    CHECK(j["median_rel_error"].get<double>() < 0.06);
    CHECK(j["p95_rel_error"].get<double>() < 0.3);
}
