// probes.json read back: strict about what an export needs (positions, boxes), lenient about
// what it does not (counts, timings), so a file from an older or newer run still exports.
#include "output/probes_file.hpp"

#include <cmath>
#include <set>

#include "core/errors.hpp"
#include "core/json_file.hpp"

namespace pp {
namespace {

using nlohmann::json;

glm::vec3 vec3At(const json& v, const std::string& field) {
    if (!v.is_array() || v.size() != 3) throw InputError(field + ": expected an array of 3 finite numbers");
    glm::vec3 out;
    for (int i = 0; i < 3; ++i) {
        if (!v[i].is_number() || !std::isfinite(v[i].get<double>()))
            throw InputError(field + ": expected an array of 3 finite numbers");
        out[i] = v[i].get<float>();
    }
    return out;
}

Box boxAt(const json& v, const std::string& field) {
    if (!v.is_object() || !v.contains("min") || !v.contains("max"))
        throw InputError(field + ": expected {\"min\": [x,y,z], \"max\": [x,y,z]}");
    Box b{vec3At(v["min"], field + ".min"), vec3At(v["max"], field + ".max")};
    for (int i = 0; i < 3; ++i)
        if (b.min[i] > b.max[i]) throw InputError(field + ": expected min <= max on every axis");
    return b;
}

ProbeRecord probeAt(const json& p, const std::string& where, size_t k) {
    if (!p.is_object()) throw InputError(where + ": expected an object");
    ProbeRecord r;
    if (p.contains("id")) {
        if (!p["id"].is_number_integer() || p["id"].get<long long>() < 0 || p["id"].get<long long>() > 999999)
            throw InputError(where + ".id: expected an integer from 0 to 999999");
        r.id = p["id"].get<int>();
    } else {
        r.id = int(k);
    }
    if (!p.contains("position")) throw InputError(where + ".position: missing; expected [x, y, z] in metres");
    r.position = vec3At(p["position"], where + ".position");
    if (p.contains("source") && p["source"].is_string()) r.source = p["source"].get<std::string>();
    // A probe with no box at all gets a point box: the engines then see a zero-size box, which
    // their importers widen; the message would be noise for hand-written files.
    r.influence = p.contains("influence") && !p["influence"].is_null()
                      ? boxAt(p["influence"], where + ".influence")
                      : Box{r.position, r.position};
    r.fittedProjection = p.contains("projection") && !p["projection"].is_null();
    r.projection = r.fittedProjection ? boxAt(p["projection"], where + ".projection") : r.influence;
    if (p.contains("baked") && !p["baked"].is_null()) {
        if (!p["baked"].is_string() || p["baked"].get<std::string>().empty())
            throw InputError(where + ".baked: expected a file name such as \"probes/000.exr\" or null");
        r.baked = p["baked"].get<std::string>();
    }
    return r;
}

} // namespace

ProbesFile parseProbesFile(const json& j, const std::string& where) {
    const std::string ours = "; expected a probes.json written by probeplace place";
    if (!j.is_object()) throw InputError(where + ": expected a JSON object" + ours);
    ProbesFile f;
    if (!j.contains("scene") || !j["scene"].is_object() || !j["scene"].contains("name") ||
        !j["scene"]["name"].is_string())
        throw InputError(where + ": scene.name: missing or not a string" + ours);
    const json& s = j["scene"];
    f.sceneName = s["name"].get<std::string>();
    if (s.contains("hash") && s["hash"].is_string()) f.sceneHash = s["hash"].get<std::string>();
    if (s.contains("file") && s["file"].is_string()) f.sceneFile = s["file"].get<std::string>();
    if (!j.contains("grid") || !j["grid"].is_object() || !j["grid"].contains("spacing") ||
        !j["grid"]["spacing"].is_number() || !(j["grid"]["spacing"].get<double>() > 0))
        throw InputError(where + ": grid.spacing: missing or not a positive number" + ours);
    f.spacing = j["grid"]["spacing"].get<float>();
    if (!j.contains("probes") || !j["probes"].is_array())
        throw InputError(where + ": probes: missing or not an array" + ours);
    std::set<int> ids;
    for (size_t k = 0; k < j["probes"].size(); ++k) {
        ProbeRecord r = probeAt(j["probes"][k], where + ": probes[" + std::to_string(k) + "]", k);
        if (!ids.insert(r.id).second)
            throw InputError(where + ": probes[" + std::to_string(k) + "].id: " + std::to_string(r.id) +
                             " appears twice; expected unique ids");
        f.probes.push_back(std::move(r));
    }
    return f;
}

ProbesFile readProbesFile(const std::filesystem::path& file) {
    ProbesFile f = parseProbesFile(readJsonFile(file, "a probes.json of probeplace place"), file.string());
    f.file = file;
    return f;
}

} // namespace pp
