// bench_report [SCENE.json ...]: what the report's plan views add to a run: the horizontal cuts of
// the scene's triangles at the heights of the grid levels the report shows (at most 12), then, for
// all levels plus each level, the SVG text, the pixels, and the PNG encoded and written (to the
// temporary folder). Prints the median of --reps=N (default 5). With no scene: scenes/station.json.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <filesystem>

#include "core/image.hpp"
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
    std::printf("%-14s %9s %6s %9s %9s %9s %9s %9s\n", "scene", "triangles", "views", "polygons", "cut (ms)",
                "svg (ms)", "px (ms)", "png (ms)");
    const std::filesystem::path png = std::filesystem::temp_directory_path() / "bench_report.png";
    for (const std::string& file : scenes) {
        const Scene scene = loadScene(file);
        size_t tris = 0;
        for (const auto& m : scene.meshes)
            tris += m.triangles.size();
        // The report's levels: the grid's, at most 12 evenly spaced (report.cpp's shownLevels).
        const float spacing = scene.grid.spacing.value_or(0.5f);
        const int ny = int((scene.grid.max.y - scene.grid.min.y) / spacing + 1e-4f) + 1,
                  shown = std::min(ny, 12);
        std::vector<float> heights;
        for (int i = 0; i < shown; ++i)
            heights.push_back(scene.grid.min.y +
                              spacing *
                                  float(shown == 1 ? 0 : std::lround(double(i) * (ny - 1) / (shown - 1))));
        std::vector<double> cutT, svgT, pxT, pngT;
        size_t polygons = 0;
        for (int r = 0; r < reps; ++r) {
            auto t0 = Clock::now();
            const report::GeometryCut cut(scene);
            std::vector<report::PlanView> views(1 + heights.size());
            for (size_t l = 0; l < heights.size(); ++l) {
                views[l + 1].geometry = cut.at(heights[l], 0.1f);
                views[0].geometry.insert(views[0].geometry.end(), views[l + 1].geometry.begin(),
                                         views[l + 1].geometry.end());
            }
            for (auto& v : views)
                v.lo = {scene.grid.min.x - spacing, scene.grid.min.z - spacing},
                v.hi = {scene.grid.max.x + spacing, scene.grid.max.z + spacing};
            cutT.push_back(seconds(t0));
            polygons = views[0].geometry.size();
            t0 = Clock::now();
            for (const auto& v : views)
                (void)report::planSvg(v, "bench");
            svgT.push_back(seconds(t0));
            std::vector<std::vector<unsigned char>> pixels;
            std::vector<glm::ivec2> sizes;
            t0 = Clock::now();
            for (const auto& v : views) {
                int w = 0, h = 0;
                pixels.push_back(report::planRaster(v, &w, &h));
                sizes.push_back({w, h});
            }
            pxT.push_back(seconds(t0));
            t0 = Clock::now();
            for (size_t i = 0; i < views.size(); ++i)
                writeRgb8(png, sizes[i].x, sizes[i].y, pixels[i]);
            pngT.push_back(seconds(t0));
        }
        std::printf("%-14s %9zu %6zu %9zu %9.1f %9.1f %9.1f %9.1f\n", scene.name.c_str(), tris,
                    heights.size() + 1, polygons, 1e3 * median(cutT), 1e3 * median(svgT), 1e3 * median(pxT),
                    1e3 * median(pngT));
    }
    std::filesystem::remove(png);
    std::printf("(%d repetitions, median; one thread; the report spreads pixels and PNGs over all cores)\n",
                reps);
    return 0;
}
