// Tracing and clustering seconds of the whole pipeline (issue "probeplace
// place", item 5): station at density 1 and 2, and a generated level of at
// least 68,000 valid points. Rendering is not what is timed here, so probes
// render at 32x16 with 1 sample; the table says so. Never fails for being slow.
//   build/bench_pipeline [--device SEL] [--rooms N] [--cache DIR] [--station2] [--no-adaptive]
// --cache DIR keeps the features and maps in a feature cache: a second run renders nothing, so
// its "after render" is the method alone. --station2 runs only the station at density 2.
#include <cstdio>
#include <cstring>
#include <string>
#include <sys/resource.h>

#include "place/pipeline.hpp"
#include "scene/generator.hpp"
#include "scene/scene_loader.hpp"

using namespace pp;

namespace {

// CPU seconds (user + system, all threads) of this process so far.
double cpuSeconds() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
           1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

} // namespace

int main(int argc, char** argv) {
    std::string device = "cpu";
    int rooms = 36;
    std::string cache;
    bool station2 = false, adaptive = true;
    for (int a = 1; a < argc; ++a) {
        if (!std::strcmp(argv[a], "--station2")) station2 = true;
        if (!std::strcmp(argv[a], "--no-adaptive")) adaptive = false;
        if (a + 1 >= argc) continue;
        if (!std::strcmp(argv[a], "--device")) device = argv[a + 1];
        if (!std::strcmp(argv[a], "--rooms")) rooms = std::atoi(argv[a + 1]);
        if (!std::strcmp(argv[a], "--cache")) cache = argv[a + 1];
    }
    struct Case {
        std::string label;
        Scene scene;
        float density;
    };
    std::vector<Case> cases;
    if (!station2) cases.push_back({"station", loadEmbeddedScene("station"), 1.0f});
    cases.push_back({"station", loadEmbeddedScene("station"), 2.0f});
    if (!station2) {
        GeneratorOptions g;
        g.rooms = rooms;
        g.seed = 1;
        const GeneratedLevel level = generateLevel(g);
        cases.push_back({"generate --rooms " + std::to_string(rooms) + " --seed 1",
                         loadSceneText(level.json, ".", "generated level"), 1.0f});
    }

    std::printf("# probeplace pipeline benchmark\n");
    std::printf(
        "device %s; probes rendered at 32x16, 1 spp, 1 bounce (rendering is not what this times); "
        "bake off; one run each; kernels from the kernel cache when it holds them (PROBEPLACE_KERNEL_CACHE); "
        "grid %s; feature cache %s\n"
        "after render: features, evaluation maps, tracing, clustering, representatives, cluster control, "
        "box fit rays, decimation, Lloyd, refinement, evaluation (box lookup); place CPU: user + system "
        "seconds "
        "of the whole place() call, all threads (the feature cache's load included)\n\n",
        device.c_str(), adaptive ? "adaptive" : "full (--no-adaptive)",
        cache.empty() ? "off" : cache.c_str());
    std::printf("| scene | density | grid points | valid | candidates | probes | render s | features s | "
                "maps s | tracing s | "
                "clustering s | tracing+clustering s | box rays s | decimation s | Lloyd s | refine s | "
                "evaluation s | "
                "after render s | probe points | place CPU s |\n"
                "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (auto& c : cases) {
        PlaceOptions o;
        o.device = device;
        o.densityScale = c.density;
        o.resolution = glm::ivec2(32, 16);
        o.spp = 1;
        o.bounces = 1;
        o.adaptive = adaptive;
        o.cacheDir = cache;
        const double cpu0 = cpuSeconds();
        const PlacementResult r = place(c.scene, o);
        const double cpu = cpuSeconds() - cpu0;
        double after = 0;
        for (const char* stage :
             {"features", "evaluation maps", "tracing", "clustering", "representatives", "cluster control",
              "box fit rays", "decimation", "lloyd", "refine", "evaluation"})
            after += r.seconds(stage);
        std::printf("| %s | %.0f | %zu | %zu | %zu | %zu | %.2f | %.2f | %.2f | %.3f | %.3f | %.3f | %.2f | "
                    "%.2f | %.2f | %.2f | %.2f | %.2f | %zu | %.2f |\n",
                    c.label.c_str(), c.density, r.counts.gridPoints, r.counts.valid, r.counts.candidates,
                    r.counts.finalProbes, r.seconds("render"), r.seconds("features"),
                    r.seconds("evaluation maps"), r.seconds("tracing"), r.seconds("clustering"),
                    r.seconds("tracing") + r.seconds("clustering"), r.seconds("box fit rays"),
                    r.seconds("decimation"), r.seconds("lloyd"), r.seconds("refine"), r.seconds("evaluation"),
                    after, r.counts.probePoints, cpu);
        std::fflush(stdout);
    }
    return 0;
}
