// Tracing and clustering seconds of the whole pipeline (issue "probeplace
// place", item 5): station at density 1 and 2, and a generated level of at
// least 68,000 valid points. Rendering is not what is timed here, so probes
// render at 32x16 with 1 sample; the table says so. Never fails for being slow.
//   build/bench_pipeline [--device SEL] [--rooms N]
#include <cstdio>
#include <cstring>
#include <string>

#include "place/pipeline.hpp"
#include "scene/generator.hpp"
#include "scene/scene_loader.hpp"

using namespace pp;

int main(int argc, char** argv) {
    std::string device = "cpu";
    int rooms = 36;
    for (int a = 1; a + 1 < argc; a += 2) {
        if (!std::strcmp(argv[a], "--device")) device = argv[a + 1];
        if (!std::strcmp(argv[a], "--rooms")) rooms = std::atoi(argv[a + 1]);
    }
    struct Case {
        std::string label;
        Scene scene;
        float density;
    };
    std::vector<Case> cases;
    cases.push_back({"station", loadEmbeddedScene("station"), 1.0f});
    cases.push_back({"station", loadEmbeddedScene("station"), 2.0f});
    GeneratorOptions g;
    g.rooms = rooms;
    g.seed = 1;
    const GeneratedLevel level = generateLevel(g);
    cases.push_back({"generate --rooms " + std::to_string(rooms) + " --seed 1",
                     loadSceneText(level.json, ".", "generated level"), 1.0f});

    std::printf("# probeplace pipeline benchmark\n");
    std::printf(
        "device %s; probes rendered at 32x16, 1 spp, 1 bounce (rendering is not what this times); "
        "bake off; one run each; kernels from the kernel cache when it holds them (PROBEPLACE_KERNEL_CACHE)\n"
        "after render: features, evaluation maps, tracing, clustering, representatives, cluster control, "
        "Lloyd, refinement, evaluation\n\n",
        device.c_str());
    std::printf("| scene | density | grid points | valid | candidates | probes | render s | features s | "
                "maps s | tracing s | "
                "clustering s | tracing+clustering s | Lloyd s | after render s |\n"
                "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (auto& c : cases) {
        PlaceOptions o;
        o.device = device;
        o.densityScale = c.density;
        o.resolution = glm::ivec2(32, 16);
        o.spp = 1;
        o.bounces = 1;
        o.bakeResolution = {0, 0};
        const PlacementResult r = place(c.scene, o);
        double after = 0;
        for (const char* stage : {"features", "evaluation maps", "tracing", "clustering", "representatives",
                                  "cluster control", "lloyd", "refine", "evaluation"})
            after += r.seconds(stage);
        std::printf(
            "| %s | %.0f | %zu | %zu | %zu | %zu | %.2f | %.2f | %.2f | %.3f | %.3f | %.3f | %.2f | %.2f |\n",
            c.label.c_str(), c.density, r.counts.gridPoints, r.counts.valid, r.counts.candidates,
            r.counts.finalProbes, r.seconds("render"), r.seconds("features"), r.seconds("evaluation maps"),
            r.seconds("tracing"), r.seconds("clustering"), r.seconds("tracing") + r.seconds("clustering"),
            r.seconds("lloyd"), after);
        std::fflush(stdout);
    }
    return 0;
}
