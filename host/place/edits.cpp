#include "place/edits.hpp"

#include <cmath>

#include <nlohmann/json.hpp>

#include "core/bounds.hpp"
#include "core/errors.hpp"
#include "core/json_file.hpp"

namespace pp {

Edits loadEdits(const std::filesystem::path& file) {
    const nlohmann::json j = readJsonFile(file, "an edits file (docs/edits.md)");
    const std::string at = file.string() + ": ";
    if (!j.is_object()) throw InputError(at + "expected an object with version, scene and edits");
    // Compared as a JSON value, not through get<int>(): 4294967297 must not read as 1.
    if (!j.contains("version") || !j["version"].is_number_integer() || j["version"] != 1)
        throw InputError(at + "version: expected 1");
    if (!j.contains("scene") || !j["scene"].is_string()) throw InputError(at + "scene: expected a string");
    if (!j.contains("edits") || !j["edits"].is_array()) throw InputError(at + "edits: expected an array");
    Edits out{file.string(), j["scene"].get<std::string>(), {}};
    const auto& list = j["edits"];
    for (size_t k = 0; k < list.size(); ++k) {
        const std::string here = at + "edits[" + std::to_string(k) + "]";
        const auto& e = list[k];
        if (!e.is_object() || !e.contains("op") || !e["op"].is_string())
            throw InputError(here +
                             ".op: expected one of delete, add, move, lock, add_cluster, delete_cluster");
        auto vec = [&](const char* field) {
            if (!e.contains(field) || !e[field].is_array() || e[field].size() != 3)
                throw InputError(here + "." + field + ": expected an array of 3 numbers (metres)");
            glm::vec3 v;
            for (int c = 0; c < 3; ++c) {
                if (!e[field][c].is_number() || !coordinateOk(e[field][c].get<double>()))
                    throw InputError(here + "." + field + ": expected an array of 3 numbers (metres), " +
                                     coordinateExpectation() + ", got " + e[field].dump());
                v[c] = e[field][c].get<float>();
            }
            return v;
        };
        const std::string op = e["op"];
        Edit ed;
        if (op == "delete")
            ed = {Edit::Op::Delete, vec("position"), {}};
        else if (op == "add")
            ed = {Edit::Op::Add, vec("position"), {}};
        else if (op == "move")
            ed = {Edit::Op::Move, vec("from"), vec("to")};
        else if (op == "lock")
            ed = {Edit::Op::Lock, vec("position"), {}};
        else if (op == "add_cluster") {
            ed = {Edit::Op::AddCluster, vec("min"), vec("max")};
            if (glm::any(glm::greaterThan(ed.a, ed.b)))
                throw InputError(here + ".min: expected min <= max on every axis");
        } else if (op == "delete_cluster")
            ed = {Edit::Op::DeleteCluster, vec("position"), {}};
        else
            throw InputError(here + ".op: '" + op +
                             "': expected one of delete, add, move, lock, add_cluster, delete_cluster");
        out.edits.push_back(ed);
    }
    return out;
}

} // namespace pp
