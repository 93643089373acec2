// bench_report [SCENE.json ...]: what the report's plan views cost per run: the horizontal cuts of
// the scene's triangles at 12 heights across its bounds (what report.html draws for 12 levels plus
// all levels), and the SVG text and pixels of one plan. Prints the median of --reps=N (default 5).
// With no scene: scenes/station.json.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "output/report_plan.hpp"
#include "scene/scene_loader.hpp"

using namespace pp;
using Clock = std::chrono::steady_clock;

namespace {

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

double seconds(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

} // namespace

int main(int argc, char** argv) {
    int reps = 5;
    std::vector<std::string> scenes;
    for (int i = 1; i < argc; ++i)
        if (std::strncmp(argv[i], "--reps=", 7) == 0)
            reps = std::max(1, std::atoi(argv[i] + 7));
        else
            scenes.push_back(argv[i]);
    if (scenes.empty()) scenes.push_back(PROBEPLACE_SOURCE_DIR "/scenes/station.json");
    std::printf("%-28s %10s %10s %10s %10s %10s\n", "scene", "triangles", "polygons", "cut 12 (ms)",
                "svg (ms)", "png px (ms)");
    for (const std::string& file : scenes) {
        const Scene scene = loadScene(file);
        size_t tris = 0;
        glm::vec3 lo(1e30f), hi(-1e30f);
        for (const auto& m : scene.meshes) {
            tris += m.triangles.size();
            for (const auto& p : m.positions)
                lo = glm::min(lo, p), hi = glm::max(hi, p);
        }
        std::vector<double> cutT, svgT, pxT;
        size_t polygons = 0;
        for (int r = 0; r < reps; ++r) {
            auto t0 = Clock::now();
            const report::GeometryCut cut(scene);
            report::PlanView v;
            v.lo = {lo.x, lo.z}, v.hi = {hi.x, hi.z};
            for (int l = 0; l < 12; ++l)
                for (auto& p : cut.at(lo.y + (hi.y - lo.y) * (l + 0.5f) / 12, 0.1f))
                    v.geometry.push_back(std::move(p));
            cutT.push_back(seconds(t0));
            polygons = v.geometry.size();
            t0 = Clock::now();
            const std::string svg = report::planSvg(v, "bench");
            svgT.push_back(seconds(t0));
            t0 = Clock::now();
            int w = 0, h = 0;
            const auto rgb = report::planRaster(v, &w, &h);
            pxT.push_back(seconds(t0));
        }
        std::printf("%-28s %10zu %10zu %10.1f %10.1f %10.1f\n", scene.name.c_str(), tris, polygons,
                    1e3 * median(cutT), 1e3 * median(svgT), 1e3 * median(pxT));
    }
    std::printf("(%d repetitions, median; one thread)\n", reps);
    return 0;
}
