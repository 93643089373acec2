// Projection boxes fitted to the geometry (DESIGN.md §8, §11): each probe's box
// has its faces on the walls, floor and ceiling around the points it serves.
// Every valid point casts six axis rays once; a probe's face on an axis is the
// median of where its served points' rays along that axis hit. The median is
// what keeps a doorway from pulling the box into the next room: only the few
// rays that pass through the opening land beyond the wall.
#pragma once
#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

#include "evaluate/lookup.hpp"

namespace pp {

class EmbreeScene;

class BoxFitter {
  public:
    /// Casts the axis rays of every point. embree may be null (no geometry): every ray misses,
    /// and a miss lands on the bounds of the points widened by `openReach` metres (with a scene:
    /// the scene's bounds), so an open side gives a far face and the lookup tends to the plain one.
    BoxFitter(const std::vector<glm::vec3>& points, const EmbreeScene* embree, int threads = 0,
              float openReach = 1000.0f);

    /// Which box order every lookup through these boxes uses: Box (the lobe at the shading point,
    /// the default) or BoxFixed (DESIGN.md §8). A fitter is what turns an evaluation, decimation,
    /// Lloyd, refinement or a baseline from the plain lookup to a box one.
    LookupModel lookup = LookupModel::Box;

    /// The box of a probe at `probe` serving `served` (indices into the points). With no served
    /// point, the probe's own axis rays give it. A probe at a position given to `fix` gets that box.
    ProjectionBox fit(const std::vector<uint32_t>& served, const glm::vec3& probe) const;

    /// A box that is given, not fitted: an existing probe's projection from the scene file. Every
    /// fit() for a probe at exactly this position returns it, whatever the probe serves, so the
    /// evaluation, decimation, Lloyd, refinement and the baselines all use it. Call before fitting.
    void fix(const glm::vec3& probe, const ProjectionBox& box);

    /// Where point p's ray along axis a (0: −x, 1: +x, 2: −y, 3: +y, 4: −z, 5: +z) hits: the
    /// coordinate on that axis.
    float hit(size_t p, int a) const { return hits_[6 * p + a]; }
    size_t size() const { return hits_.size() / 6; }

  private:
    std::array<float, 6> cast(const glm::vec3& o) const;
    const EmbreeScene* embree_;
    glm::vec3 openMin_, openMax_;
    std::vector<float> hits_; ///< 6 per point
    std::vector<std::pair<glm::vec3, ProjectionBox>> fixed_;
};

} // namespace pp
