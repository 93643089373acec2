// The report's lead picture (docs/report.md): the level seen from above at one slice height, with
// the walls cut from the scene's triangles, the probes with their ids and projection boxes, and
// the importance and exclude volumes. One PlanView feeds both the page's SVG and report/NNN.png.
#pragma once
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "output/probes_file.hpp"
#include "place/pipeline.hpp"
#include "scene/scene.hpp"

namespace pp::report {

using Polygon = std::vector<glm::vec2>; ///< world (x, z), metres

/// The scene cut by horizontal planes, each triangle once, for any number of heights.
class GeometryCut {
  public:
    explicit GeometryCut(const Scene& scene);
    /// Filled shapes at height y: each cut segment as a band of `wall` metres behind its surface,
    /// and the whole section of every closed solid (boxes, furniture).
    std::vector<Polygon> at(float y, float wall) const;

  private:
    struct Mesh {
        const TriangleMesh* mesh;
        bool solid; ///< closed, normals outwards: its section is filled
    };
    std::vector<Mesh> meshes_;
};

struct PlanProbe {
    ProbeRecord probe;
    bool here = true;         ///< at this slice (all probes are, on the all-levels view)
    std::string tooltip;      ///< plain text: the probe's numbers
    bool nearSurface = false; ///< closer to a surface than the run's probe clearance
};

/// A room of the level (grid/rooms.hpp) as the top view labels it: where, and its probe count.
struct PlanRoom {
    glm::vec2 at{0.0f}; ///< world (x, z) of its label
    int probes = 0;
};

struct PlanView {
    std::string title;             ///< plain text
    int level = -1;                ///< grid level, -1: all levels
    glm::vec2 lo{0.0f}, hi{0.0f};  ///< world (x, z) shown
    std::vector<Polygon> geometry; ///< filled walls
    std::vector<Box> importance, exclude;
    std::vector<PlanProbe> probes;
    std::vector<PlanRoom> rooms; ///< on the all-levels view only
};

/// The views: all levels first (every cut overlaid, every probe), then one per level in `levels`.
std::vector<PlanView> planViews(const PlacementResult& r, const ProbesFile& probes, const Scene* scene,
                                const std::vector<int>& levels);

/// The view as an SVG (geometry marked class="geometry", probes class="probe-mark").
std::string planSvg(const PlanView& v, const std::string& id);

/// The same picture rasterised, 8-bit RGB rows from the top; *width, *height receive its size.
std::vector<unsigned char> planRaster(const PlanView& v, int* width, int* height);

} // namespace pp::report
