// An artist's edits to a placement (docs/edits.md), fed back into the cleanup
// as in the paper's figure 7 and honoured on every re-run: the file's parser, the
// check made before any rendering, and the interpreter that applies them last.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "evaluate/error.hpp"
#include "grid/grid.hpp"
#include "place/probe_list.hpp"

namespace pp {

struct Edit {
    enum class Op { Delete, Add, Move, Lock, AddCluster, DeleteCluster };
    Op op = Op::Delete;
    glm::vec3 a{0.0f}; ///< position, from, or min
    glm::vec3 b{0.0f}; ///< to, or max
};

struct Edits {
    std::string file;  ///< for messages
    std::string scene; ///< the scene name the edits were made against
    std::vector<Edit> edits;
};

/// Reads and checks an edits file; throws InputError naming the file and edits[k].FIELD.
Edits loadEdits(const std::filesystem::path& file);

/// Before any rendering: every probe an edit places (add, move) must sit inside the grid with a
/// valid nearest grid point (InputError naming edits[k].FIELD); warns when the edits were made
/// against another scene.
void checkEdits(const Edits& edits, const Grid& grid, const std::string& sceneName);

/// Appends to offGrid the positions of the probes the edits place (add, lock: the position;
/// move: the destination), which are rendered with the other off-grid probes. Returns, per edit,
/// the index its probe has there.
std::vector<size_t> editProbePositions(const Edits& edits, std::vector<glm::vec3>& offGrid);

/// What the edits apply to: the valid points, their maps and grid indices, the grid spacing
/// (an edit names the probe within one spacing), and the off-grid maps with each edit's index.
struct EditContext {
    const std::vector<glm::vec3>& points;
    const EvalMaps& maps;
    const std::vector<uint32_t>& validGrid;
    float spacing;
    const EvalMaps& offMaps;
    const std::vector<size_t>& editOff;
};

/// Applies the edits in order to the final probes; an edit that names no probe warns and is
/// ignored. Returns the number ignored.
size_t applyEdits(const Edits& edits, const EditContext& at, ProbeList& list);

} // namespace pp
