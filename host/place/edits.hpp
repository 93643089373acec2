// An artist's edits to a placement (docs/edits.md), fed back into the cleanup
// as in the paper's figure 7 and honoured on every re-run.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include <glm/glm.hpp>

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

} // namespace pp
