// The render memo (render/render_memo.hpp): the bits of a render, and only the probes it lacks
// rendered.
#include <filesystem>
#include <vector>

#include "../fixture.hpp"
#include "render/path_tracer.hpp"
#include "render/render_memo.hpp"
#include "scene/scene_loader.hpp"

using namespace pp;

TEST_CASE("a render memo gives a render's bits and renders only the probes it lacks", "[render]") {
    const Scene scene =
        loadScene(std::filesystem::path(PROBEPLACE_SOURCE_DIR) / "scenes/room_single_light.json");
    const EmbreeScene embree(scene);
    RenderOptions ro;
    ro.width = 16, ro.height = 8, ro.spp = 2, ro.bounces = 1;
    const std::vector<glm::vec3> at{{1.0f, 1.2f, 1.0f}, {2.0f, 1.5f, 2.5f}, {3.0f, 1.0f, 1.5f}};
    const std::vector<uint64_t> ids{4, 9, 11};
    const size_t probe = size_t(3) * ro.width * ro.height;
    std::vector<float> direct(3 * probe);
    ProbeRenderer(scene, embree).render(at, ids, ro, direct.data());

    // A memo in front of the renderer, with a count of the probes that reach the renderer.
    auto memo = std::make_shared<RenderMemo>();
    const ProbeRenderer plain(scene, embree);
    size_t rendered = 0;
    auto viaMemo = [&](size_t first, size_t n, const RenderOptions& o) {
        std::vector<float> out(n * probe);
        memo->render(std::span(at).subspan(first, n), std::span(ids).subspan(first, n), o, out.data(),
                     [&](std::span<const glm::vec3> p, std::span<const uint64_t> i, float* fresh) {
                         rendered += p.size();
                         plain.render(p, i, o, fresh);
                     });
        return out;
    };
    CHECK(viaMemo(0, 2, ro) == std::vector<float>(direct.begin(), direct.begin() + 2 * probe));
    CHECK(rendered == 2);
    CHECK(viaMemo(1, 2, ro) == std::vector<float>(direct.begin() + probe, direct.end()));
    CHECK(rendered == 3); // the second probe came from the memo
    CHECK(memo->size() == 3);
    RenderOptions other = ro;
    other.seed = ro.seed + 1;
    viaMemo(0, 1, other); // other options: another probe
    CHECK(rendered == 4);
    // The bake's sampling options change the pixels too: each is another probe.
    for (auto set :
         {+[](RenderOptions& o) { o.sunsApart = true; }, +[](RenderOptions& o) { o.stratifyPixels = true; },
          +[](RenderOptions& o) { o.stratifyPaths = true; }, +[](RenderOptions& o) { o.emissionSpp = 4; }}) {
        RenderOptions o = ro;
        set(o);
        viaMemo(0, 1, o);
    }
    CHECK(rendered == 8);

    // The renderer with the memo gives the same bits, rendering nothing more.
    std::vector<float> again(3 * probe);
    ProbeRenderer(scene, embree, memo).render(at, ids, ro, again.data());
    CHECK(again == direct);
    CHECK(memo->size() == 8);
}
