#include "place/edits.hpp"

#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "core/errors.hpp"
#include "core/json_file.hpp"
#include "scene/scene.hpp"

namespace pp {

Edits loadEdits(const std::filesystem::path& file) {
    const nlohmann::json j = readJsonFile(file, "an edits file (docs/edits.md)");
    const std::string at = file.string() + ": ";
    if (!j.is_object()) throw InputError(at + "expected an object with version, scene and edits");
    if (!j.contains("version") || !j["version"].is_number_integer() || j["version"].get<int>() != 1)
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
                if (!e[field][c].is_number() || !std::isfinite(e[field][c].get<double>()))
                    throw InputError(here + "." + field + ": expected an array of 3 finite numbers (metres)");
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

namespace pp {
namespace {

// The grid point nearest p is inside the grid and valid.
bool admissible(const Grid& grid, glm::vec3 p) {
    const glm::vec3 g = (p - grid.min) / grid.spacing;
    const glm::ivec3 n = glm::ivec3(glm::floor(g + 0.5f));
    if (glm::any(glm::lessThan(g, glm::vec3(-0.5f))) || glm::any(glm::greaterThanEqual(n, grid.dims)) ||
        glm::any(glm::lessThan(n, glm::ivec3(0))))
        return false;
    return grid.valid(grid.index(n.x, n.y, n.z));
}

PlacedProbe artist(glm::vec3 p, int32_t point) {
    PlacedProbe a;
    a.position = p;
    a.point = point;
    a.source = ProbeSource::Existing;
    a.representative = Representative::Artist;
    return a;
}

// The probe an edit names: the nearest within one grid spacing, ties to the lowest index.
size_t named(const std::vector<PlacedProbe>& probes, glm::vec3 p, float spacing) {
    size_t which = SIZE_MAX;
    float best = spacing * 1.0001f;
    for (size_t i = 0; i < probes.size(); ++i)
        if (float d = glm::distance(probes[i].position, p); d <= best && (which == SIZE_MAX || d < best))
            best = d, which = i;
    return which;
}

} // namespace

void checkEdits(const Edits& edits, const Grid& grid, const std::string& sceneName) {
    for (size_t k = 0; k < edits.edits.size(); ++k) {
        const Edit& e = edits.edits[k];
        const bool places = e.op == Edit::Op::Add || e.op == Edit::Op::Move;
        const glm::vec3 p = e.op == Edit::Op::Move ? e.b : e.a;
        if (places && !admissible(grid, p))
            throw InputError(edits.file + ": edits[" + std::to_string(k) + "]." +
                             (e.op == Edit::Op::Move ? "to" : "position") +
                             ": expected a position inside the grid whose nearest grid point is valid");
    }
    if (edits.scene != sceneName)
        std::fprintf(stderr, "probeplace: warning: %s was made against scene '%s', not '%s'\n",
                     edits.file.c_str(), edits.scene.c_str(), sceneName.c_str());
}

std::vector<size_t> editProbePositions(const Edits& edits, std::vector<glm::vec3>& offGrid) {
    std::vector<size_t> index;
    for (const Edit& e : edits.edits) {
        index.push_back(offGrid.size());
        if (e.op == Edit::Op::Add || e.op == Edit::Op::Lock)
            offGrid.push_back(e.a);
        else if (e.op == Edit::Op::Move)
            offGrid.push_back(e.b);
    }
    return index;
}

size_t applyEdits(const Edits& edits, const EditContext& at, ProbeList& list) {
    size_t ignored = 0;
    auto note = [&](size_t k, const std::string& why) {
        ++ignored;
        std::fprintf(stderr, "probeplace: warning: %s: edits[%zu]: %s; edit ignored\n", edits.file.c_str(), k,
                     why.c_str());
    };
    const std::string none = "no probe within one grid spacing of the position";
    for (size_t k = 0; k < edits.edits.size(); ++k) {
        const Edit& e = edits.edits[k];
        const size_t i = e.op == Edit::Op::AddCluster ? SIZE_MAX : named(list.probes, e.a, at.spacing);
        switch (e.op) {
        case Edit::Op::Delete:
            if (i == SIZE_MAX)
                note(k, none);
            else
                list.erase(i);
            break;
        case Edit::Op::DeleteCluster:
            if (i == SIZE_MAX)
                note(k, none);
            else if (list.probes[i].source == ProbeSource::Existing)
                note(k, "it names an existing or added probe, which has no cluster");
            else
                list.erase(i);
            break;
        case Edit::Op::Add:
            list.append(artist(e.a, -1), at.offMaps, at.editOff[k]);
            break;
        case Edit::Op::Move:
            if (i == SIZE_MAX)
                note(k, none);
            else
                list.erase(i);
            list.append(artist(e.b, -1), at.offMaps, at.editOff[k]);
            break;
        case Edit::Op::Lock:
            // Keep a probe exactly here: the one named takes the position, or one is added.
            if (i != SIZE_MAX) list.erase(i);
            list.append(artist(e.a, -1), at.offMaps, at.editOff[k]);
            break;
        case Edit::Op::AddCluster: {
            // The valid points in the box get a probe of their own, at their medoid; automatic
            // probes inside the box give way to it.
            const Box box{e.a, e.b};
            std::vector<uint32_t> inside;
            for (uint32_t v = 0; v < at.points.size(); ++v)
                if (box.contains(at.points[v])) inside.push_back(v);
            if (inside.empty()) {
                note(k, "the box holds no valid grid point");
                break;
            }
            for (size_t j = list.probes.size(); j-- > 0;)
                if (list.probes[j].source != ProbeSource::Existing && box.contains(list.probes[j].position))
                    list.erase(j);
            const uint32_t m = medoid(at.maps, inside, at.validGrid);
            list.append(artist(at.points[m], int32_t(m)), at.maps, m);
            break;
        }
        }
    }
    return ignored;
}

} // namespace pp
