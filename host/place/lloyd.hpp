// Lloyd refinement of the automatic probes: every valid point goes to its nearest probe, each
// automatic probe moves to the medoid of the points it serves, for as long as something moves
// and the mean error does not rise. Existing and artist probes stay where they are. A round is
// evaluated incrementally (evaluate/reevaluate.hpp): only the points whose probe or box changes are
// read again, and a round whose 4096-point stride sample says the mean rises stops there.
#pragma once
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "evaluate/evaluate.hpp"
#include "place/probe_list.hpp"
#include "render/embree_scene.hpp"

namespace pp {

/// Moves probes [0, movable) of list; ev is the list's evaluation on entry and on return.
/// points/maps/validGrid: the valid points, their maps and grid indices (the medoid's tie-break).
/// boxes: the box lookup (null: plain); then a probe moves to the box medoid of its points (the
/// member whose map, read through the probe's box, best matches theirs). Returns the rounds taken.
int lloyd(const std::vector<glm::vec3>& points, const EvalMaps& maps, const std::vector<uint32_t>& validGrid,
          const EmbreeScene& embree, size_t movable, int maxRounds, ProbeList& list, Evaluation& ev,
          const BoxFitter* boxes = nullptr);

} // namespace pp
