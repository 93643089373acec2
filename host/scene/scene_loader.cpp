// Scene JSON (docs/scene-format.md) to pp::Scene. Strict on purpose: every object
// lists the keys it accepts, so a typo is an error that names the field
// rather than a silently ignored setting. The defaults, units and choices are
// written down in docs/scene-format.md; keep the two in step.
#include "scene/scene_loader.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include <glm/gtc/matrix_transform.hpp>
#include <nlohmann/json.hpp>

#include "core/bounds.hpp"
#include "core/data_dir.hpp"
#include "core/embedded.hpp"
#include "core/errors.hpp"
#include "core/ranges.hpp"
#include "scene/mesh_files.hpp"
#include "scene/mesh_import.hpp"
#include "scene/shapes.hpp"

namespace pp {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// ---- messages -------------------------------------------------------------------------------

std::string fmtNumber(double v) {
    std::ostringstream s;
    s << v;
    return s.str();
}

/// "a string", "an array of 2 elements", "the number 3": what a value is, for "got ..." messages.
std::string describe(const json& j) {
    switch (j.type()) {
    case json::value_t::null:
        return "null";
    case json::value_t::boolean:
        return j.get<bool>() ? "true" : "false";
    case json::value_t::string:
        return "a string";
    case json::value_t::array:
        return j.size() == 1 ? "an array of 1 element"
                             : "an array of " + std::to_string(j.size()) + " elements";
    case json::value_t::object:
        return "an object";
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
    case json::value_t::number_float:
        return "the number " + j.dump();
    default:
        return "an unsupported value";
    }
}

std::string child(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
}
std::string item(const std::string& path, size_t i) {
    return path + "[" + std::to_string(i) + "]";
}

struct Ctx {
    std::string label;
    fs::path baseDir;
    SceneWarnings* warnings = nullptr;
    float scale = 1.0f; ///< top-level "scale": file units to metres

    [[noreturn]] void fail(const std::string& path, const std::string& what) const {
        throw InputError(label + ": " + (path.empty() ? "" : path + ": ") + what);
    }
    void warn(const std::string& what) const {
        std::string msg = label + ": " + what;
        if (warnings)
            warnings->push_back(msg);
        else
            std::fprintf(stderr, "probeplace: warning: %s\n", msg.c_str());
    }
};

// ---- typed access ---------------------------------------------------------------------------

/// Checks that j is an object whose keys are all in `allowed`.
void checkObject(const Ctx& c, const json& j, const std::string& path,
                 std::initializer_list<const char*> allowed) {
    if (!j.is_object()) c.fail(path, "expected an object, got " + describe(j));
    for (auto it = j.begin(); it != j.end(); ++it) {
        bool ok = false;
        for (const char* a : allowed)
            ok = ok || it.key() == a;
        if (!ok) {
            std::string list;
            for (const char* a : allowed)
                list += std::string(list.empty() ? "" : ", ") + a;
            c.fail(child(path, it.key()), "unknown field (expected one of: " + list + ")");
        }
    }
}

const json* find(const json& obj, const char* key) {
    auto it = obj.find(key);
    return it == obj.end() ? nullptr : &*it;
}

double number(const Ctx& c, const json& j, const std::string& path) {
    if (!j.is_number()) c.fail(path, "expected a number, got " + describe(j));
    double v = j.get<double>();
    if (!std::isfinite(v) || std::fabs(v) > double(std::numeric_limits<float>::max()))
        c.fail(path, "expected a finite number, got " + j.dump());
    return v;
}

/// A number with lo <= v (or lo < v when openLo) and v <= hi (or v < hi when openHi).
double numberIn(const Ctx& c, const json& j, const std::string& path, double lo, double hi,
                bool openLo = false, bool openHi = false) {
    double v = number(c, j, path);
    bool ok = (openLo ? v > lo : v >= lo) && (openHi ? v < hi : v <= hi);
    if (!ok) {
        std::string range;
        if (hi == std::numeric_limits<double>::infinity())
            range = std::string(openLo ? "> " : ">= ") + fmtNumber(lo);
        else
            range = std::string("in ") + (openLo ? "(" : "[") + fmtNumber(lo) + ", " + fmtNumber(hi) +
                    (openHi ? ")" : "]");
        c.fail(path, "expected a number " + range + ", got " + j.dump());
    }
    return v;
}

/// A field whose range the command line shares (core/ranges.hpp): the same words either way.
int64_t integer(const Ctx& c, const json& j, const std::string& path, const IntRange& r) {
    if (!j.is_number_integer()) c.fail(path, "expected an integer, got " + describe(j));
    if ((j.is_number_unsigned() && j.get<uint64_t>() > uint64_t(std::numeric_limits<int64_t>::max())) ||
        !r.contains(j.get<int64_t>()))
        c.fail(path, "expected " + r.expected() + ", got " + j.dump());
    return j.get<int64_t>();
}

double numberIn(const Ctx& c, const json& j, const std::string& path, const RealRange& r) {
    const double v = number(c, j, path);
    if (!r.contains(v)) c.fail(path, "expected " + r.expected() + ", got " + j.dump());
    return v;
}

int64_t integer(const Ctx& c, const json& j, const std::string& path, int64_t lo, int64_t hi) {
    if (!j.is_number_integer()) c.fail(path, "expected an integer, got " + describe(j));
    if (j.is_number_unsigned() && j.get<uint64_t>() > uint64_t(std::numeric_limits<int64_t>::max()))
        c.fail(path, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " +
                         j.dump());
    int64_t v = j.get<int64_t>();
    if (v < lo || v > hi)
        c.fail(path, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " +
                         j.dump());
    return v;
}

bool boolean(const Ctx& c, const json& j, const std::string& path) {
    if (!j.is_boolean()) c.fail(path, "expected true or false, got " + describe(j));
    return j.get<bool>();
}

std::string string(const Ctx& c, const json& j, const std::string& path) {
    if (!j.is_string()) c.fail(path, "expected a string, got " + describe(j));
    return j.get<std::string>();
}

const json& array(const Ctx& c, const json& j, const std::string& path) {
    if (!j.is_array()) c.fail(path, "expected an array, got " + describe(j));
    return j;
}

glm::vec3 vec3(const Ctx& c, const json& j, const std::string& path) {
    if (!j.is_array() || j.size() != 3) c.fail(path, "expected an array of 3 numbers, got " + describe(j));
    glm::vec3 v;
    for (int k = 0; k < 3; ++k) {
        if (!j[k].is_number())
            c.fail(path, "expected an array of 3 numbers, but element " + std::to_string(k) + " is " +
                             describe(j[k]));
        v[k] = float(number(c, j[k], item(path, k)));
    }
    return v;
}

/// An RGB triple with every channel >= 0 (and < hiExclusive when given).
glm::vec3 colour(const Ctx& c, const json& j, const std::string& path, float hiExclusive = 0.0f) {
    glm::vec3 v = vec3(c, j, path);
    for (int k = 0; k < 3; ++k) {
        if (v[k] < 0.0f || (hiExclusive > 0.0f && v[k] >= hiExclusive)) {
            std::string range = hiExclusive > 0.0f ? "in [0, " + fmtNumber(hiExclusive) + ")" : ">= 0";
            c.fail(path, "expected every channel " + range + ", got " + j.dump());
        }
    }
    return v;
}

glm::vec3 direction(const Ctx& c, const json& j, const std::string& path) {
    glm::vec3 v = vec3(c, j, path);
    float len = glm::length(v);
    if (!(len > 1e-12f)) c.fail(path, "expected a non-zero direction, got " + j.dump());
    return v / len;
}

/// A point in metres (after the scene's scale), within the coordinate bound of core/bounds.hpp.
glm::vec3 position(const Ctx& c, const json& j, const std::string& path) {
    const glm::vec3 p = c.scale * vec3(c, j, path);
    if (!coordinateOk(p))
        c.fail(path, coordinateExpectation() + (c.scale != 1.0f ? " after the scene's scale" : "") +
                         ", got " + j.dump());
    return p;
}

/// The four corners of a parallelogram must stay within the bound too (a quad's u and v).
void checkCorners(const Ctx& c, const std::string& path, glm::vec3 corner, glm::vec3 u, glm::vec3 v) {
    for (const glm::vec3& p : {corner + u, corner + v, corner + u + v})
        if (!coordinateOk(p)) c.fail(path, "corner + u + v: " + coordinateExpectation());
}

/// {"min": [..], "max": [..]} with min < max on every axis; extra keys are the caller's.
Box box(const Ctx& c, const json& j, const std::string& path) {
    const json* mn = find(j, "min");
    const json* mx = find(j, "max");
    if (!mn) c.fail(child(path, "min"), "required field is missing (expected an array of 3 numbers)");
    if (!mx) c.fail(child(path, "max"), "required field is missing (expected an array of 3 numbers)");
    Box b{position(c, *mn, child(path, "min")), position(c, *mx, child(path, "max"))};
    for (int k = 0; k < 3; ++k)
        if (!(b.min[k] < b.max[k]))
            c.fail(path,
                   "expected min < max on every axis, got min " + mn->dump() + " and max " + mx->dump());
    return b;
}

const json& required(const Ctx& c, const json& obj, const char* key, const std::string& path,
                     const char* what) {
    const json* v = find(obj, key);
    if (!v) c.fail(child(path, key), std::string("required field is missing (expected ") + what + ")");
    return *v;
}

// ---- materials ------------------------------------------------------------------------------

struct Materials {
    std::vector<Material>* list;
    std::map<std::string, uint32_t> byName;

    uint32_t add(Material m) {
        list->push_back(std::move(m));
        return uint32_t(list->size() - 1);
    }
    /// The scene's "default" material (grey 0.5), created when first needed.
    uint32_t fallback() {
        auto it = byName.find("default");
        if (it != byName.end()) return it->second;
        uint32_t id = add(Material{"default", glm::vec3(0.5f), glm::vec3(0.0f)});
        byName["default"] = id;
        return id;
    }
    uint32_t lookup(const Ctx& c, const json* j, const std::string& path) {
        if (!j) return fallback();
        std::string name = string(c, *j, path);
        auto it = byName.find(name);
        if (it != byName.end()) return it->second;
        if (name == "default") return fallback();
        std::string known;
        for (auto& [n, id] : byName)
            known += (known.empty() ? "" : ", ") + n;
        c.fail(path, "unknown material \"" + name +
                         "\" (the scene defines: " + (known.empty() ? "none" : known) + ")");
    }
};

void readMaterials(const Ctx& c, const json& j, Materials& mats) {
    const std::string path = "materials";
    if (!j.is_object()) c.fail(path, "expected an object mapping names to materials, got " + describe(j));
    for (auto it = j.begin(); it != j.end(); ++it) {
        std::string p = child(path, it.key());
        checkObject(c, it.value(), p, {"albedo", "emission"});
        Material m;
        m.name = it.key();
        if (auto* a = find(it.value(), "albedo")) m.albedo = colour(c, *a, child(p, "albedo"), 1.0f);
        if (auto* e = find(it.value(), "emission")) m.emission = colour(c, *e, child(p, "emission"));
        mats.byName[m.name] = mats.add(m);
    }
}

// ---- mesh files -----------------------------------------------------------------------------

/// A mesh shape's file (checked to exist) and its transform: shared by the loader and
/// meshFileShapes, so that both say the same.
MeshFileShape meshShape(const Ctx& c, const json& shape, const std::string& path) {
    checkObject(c, shape, path,
                {"type", "file", "scale", "translate", "rotate_deg", "material", "flip_winding"});
    const std::string fileField = child(path, "file");
    std::string name = string(c, required(c, shape, "file", path, "a mesh file path"), fileField);
    if (name.empty()) c.fail(fileField, "expected a mesh file path, got an empty string");
    fs::path file = fs::path(name).is_absolute() ? fs::path(name) : c.baseDir / name;
    std::error_code ec;
    if (!fs::is_regular_file(file, ec))
        c.fail(fileField, "mesh file not found: " + file.lexically_normal().string());

    // Step 1: the JSON transform, p' = sceneScale * (T + R (S p)), R = Rz Ry Rx (XYZ Euler).
    glm::vec3 s(1.0f), t(0.0f), r(0.0f);
    if (auto* j = find(shape, "scale")) {
        if (j->is_number()) {
            s = glm::vec3(float(number(c, *j, child(path, "scale"))));
        } else {
            s = vec3(c, *j, child(path, "scale"));
        }
        for (int k = 0; k < 3; ++k)
            if (s[k] == 0.0f) c.fail(child(path, "scale"), "expected a non-zero scale, got " + j->dump());
    }
    if (auto* j = find(shape, "translate")) t = vec3(c, *j, child(path, "translate"));
    if (auto* j = find(shape, "rotate_deg")) r = vec3(c, *j, child(path, "rotate_deg"));
    // Some exporters wind every face clockwise (dutility.obj): this turns the whole mesh inside out.
    bool flipWinding = false;
    if (auto* j = find(shape, "flip_winding")) flipWinding = boolean(c, *j, child(path, "flip_winding"));
    glm::mat4 m(1.0f);
    m = glm::scale(m, glm::vec3(c.scale));
    m = glm::translate(m, t);
    m = glm::rotate(m, glm::radians(r.z), glm::vec3(0, 0, 1));
    m = glm::rotate(m, glm::radians(r.y), glm::vec3(0, 1, 0));
    m = glm::rotate(m, glm::radians(r.x), glm::vec3(1, 0, 0));
    m = glm::scale(m, s);
    return {fileField, file, m, flipWinding};
}

void loadMeshFile(const Ctx& c, const json& shape, const std::string& path, Scene& scene, Materials& mats) {
    const MeshFileShape ms = meshShape(c, shape, path);
    const uint32_t fallback = mats.lookup(c, find(shape, "material"), child(path, "material"));
    importMesh(MeshImport{ms.file, ms.transform, ms.flipWinding, fallback, c.label, ms.field}, scene,
               [&c](const std::string& what) { c.warn(what); });
}

void readShape(const Ctx& c, const json& j, const std::string& path, Scene& scene, Materials& mats) {
    if (!j.is_object()) c.fail(path, "expected an object, got " + describe(j));
    const std::string type = string(
        c, required(c, j, "type", path, "\"room\", \"box\", \"quad\" or \"mesh\""), child(path, "type"));
    TriangleMesh mesh;
    mesh.source = path + " (" + type + ")";
    if (type == "room" || type == "box") {
        if (type == "room")
            checkObject(c, j, path, {"type", "min", "max", "material", "openings"});
        else
            checkObject(c, j, path, {"type", "min", "max", "material"});
        Box b = box(c, j, path);
        std::vector<Box> openings;
        if (auto* o = find(j, "openings")) {
            const std::string op = child(path, "openings");
            for (size_t k = 0; k < array(c, *o, op).size(); ++k) {
                checkObject(c, (*o)[k], item(op, k), {"min", "max"});
                openings.push_back(box(c, (*o)[k], item(op, k)));
            }
        }
        uint32_t mat = mats.lookup(c, find(j, "material"), child(path, "material"));
        appendBox(mesh, b, type == "room", mat, openings);
    } else if (type == "quad") {
        checkObject(c, j, path, {"type", "corner", "u", "v", "material"});
        glm::vec3 corner =
            position(c, required(c, j, "corner", path, "an array of 3 numbers"), child(path, "corner"));
        glm::vec3 u = c.scale * vec3(c, required(c, j, "u", path, "an array of 3 numbers"), child(path, "u"));
        glm::vec3 v = c.scale * vec3(c, required(c, j, "v", path, "an array of 3 numbers"), child(path, "v"));
        if (!(glm::length(glm::cross(u, v)) > 1e-9f * glm::length(u) * glm::length(v)) ||
            glm::length(u) == 0.0f)
            c.fail(path, "expected u and v to be non-zero and not parallel");
        checkCorners(c, path, corner, u, v);
        uint32_t mat = mats.lookup(c, find(j, "material"), child(path, "material"));
        appendQuad(mesh, corner, u, v, mat);
    } else if (type == "mesh") {
        loadMeshFile(c, j, path, scene, mats);
        return;
    } else {
        c.fail(child(path, "type"),
               "unknown shape type \"" + type + "\" (expected \"room\", \"box\", \"quad\" or \"mesh\")");
    }
    scene.meshes.push_back(std::move(mesh));
}

void readLight(const Ctx& c, const json& j, const std::string& path, Scene& scene) {
    if (!j.is_object()) c.fail(path, "expected an object, got " + describe(j));
    const std::string type = string(
        c, required(c, j, "type", path, "\"point\", \"spot\", \"quad\" or \"sun\""), child(path, "type"));
    Light l;
    l.angleDeg = 0.0f;
    if (type == "point" || type == "spot") {
        if (type == "point") {
            checkObject(c, j, path, {"type", "position", "intensity"});
            l.type = LightType::Point;
        } else {
            checkObject(c, j, path, {"type", "position", "intensity", "direction", "angle_deg", "blend"});
            l.type = LightType::Spot;
            l.angleDeg = 45.0f;
            if (auto* d = find(j, "direction")) l.direction = direction(c, *d, child(path, "direction"));
            if (auto* a = find(j, "angle_deg"))
                l.angleDeg = float(numberIn(c, *a, child(path, "angle_deg"), 0.0, 90.0, true));
            if (auto* b = find(j, "blend")) l.blend = float(numberIn(c, *b, child(path, "blend"), 0.0, 1.0));
        }
        l.position =
            position(c, required(c, j, "position", path, "an array of 3 numbers"), child(path, "position"));
        l.intensity = glm::vec3(1.0f);
        if (auto* i = find(j, "intensity")) l.intensity = colour(c, *i, child(path, "intensity"));
    } else if (type == "quad") {
        checkObject(c, j, path, {"type", "corner", "u", "v", "radiance"});
        l.type = LightType::Quad;
        l.corner =
            position(c, required(c, j, "corner", path, "an array of 3 numbers"), child(path, "corner"));
        l.u = c.scale * vec3(c, required(c, j, "u", path, "an array of 3 numbers"), child(path, "u"));
        l.v = c.scale * vec3(c, required(c, j, "v", path, "an array of 3 numbers"), child(path, "v"));
        if (!(glm::length(glm::cross(l.u, l.v)) > 1e-9f * glm::length(l.u) * glm::length(l.v)) ||
            glm::length(l.u) == 0.0f)
            c.fail(path, "expected u and v to be non-zero and not parallel");
        checkCorners(c, path, l.corner, l.u, l.v);
        l.radiance = glm::vec3(1.0f);
        if (auto* r = find(j, "radiance")) l.radiance = colour(c, *r, child(path, "radiance"));
    } else if (type == "sun") {
        checkObject(c, j, path, {"type", "direction", "radiance", "angle_deg"});
        l.type = LightType::Sun;
        l.angleDeg = 0.53f;
        l.radiance = glm::vec3(1.0f);
        if (auto* d = find(j, "direction")) l.direction = direction(c, *d, child(path, "direction"));
        if (auto* r = find(j, "radiance")) l.radiance = colour(c, *r, child(path, "radiance"));
        if (auto* a = find(j, "angle_deg"))
            l.angleDeg = float(numberIn(c, *a, child(path, "angle_deg"), 0.0, 90.0));
    } else {
        c.fail(child(path, "type"),
               "unknown light type \"" + type + "\" (expected \"point\", \"spot\", \"quad\" or \"sun\")");
    }
    scene.lights.push_back(l);
}

std::vector<glm::vec3> points(const Ctx& c, const json& j, const std::string& path) {
    std::vector<glm::vec3> out;
    for (size_t k = 0; k < array(c, j, path).size(); ++k)
        out.push_back(position(c, j[k], item(path, k)));
    return out;
}

/// existing_probes: each [x, y, z], or {"position": [x, y, z], "projection": {"min", "max"}} with
/// the probe's projection box (min < max on every axis, within the coordinate bound).
void readExistingProbes(const Ctx& c, const json& j, Scene& scene) {
    for (size_t k = 0; k < array(c, j, "existing_probes").size(); ++k) {
        const std::string p = item("existing_probes", k);
        const json& e = j[k];
        if (!e.is_object()) {
            scene.existingProbes.push_back(position(c, e, p));
            scene.existingProjections.emplace_back();
            continue;
        }
        checkObject(c, e, p, {"position", "projection"});
        scene.existingProbes.push_back(
            position(c, required(c, e, "position", p, "an array of 3 numbers"), child(p, "position")));
        std::optional<Box> projection;
        if (auto* b = find(e, "projection")) {
            checkObject(c, *b, child(p, "projection"), {"min", "max"});
            projection = box(c, *b, child(p, "projection"));
        }
        scene.existingProjections.push_back(projection);
    }
}

/// Parses JSON text with line and column in the error, and rejects duplicate keys.
json parseStrict(const Ctx& c, const std::string& text) {
    std::vector<std::set<std::string>> keys;
    std::string duplicate;
    auto cb = [&](int, json::parse_event_t ev, json& parsed) {
        if (ev == json::parse_event_t::object_start) keys.emplace_back();
        if (ev == json::parse_event_t::object_end && !keys.empty()) keys.pop_back();
        if (ev == json::parse_event_t::key && !keys.empty() && duplicate.empty()) {
            std::string k = parsed.get<std::string>();
            if (!keys.back().insert(k).second) duplicate = k;
        }
        return true;
    };
    try {
        json j = json::parse(text, cb);
        if (!duplicate.empty()) c.fail("", "the key \"" + duplicate + "\" appears twice in one object");
        return j;
    } catch (const json::parse_error& e) {
        size_t line = 1, col = 1;
        for (size_t i = 0; i + 1 < e.byte && i < text.size(); ++i) {
            if (text[i] == '\n') {
                ++line;
                col = 1;
            } else {
                ++col;
            }
        }
        std::string what = e.what();
        auto pos = what.find("syntax error");
        c.fail("", "invalid JSON at line " + std::to_string(line) + ", column " + std::to_string(col) + ": " +
                       (pos == std::string::npos ? what : what.substr(pos)));
    } catch (const json::exception& e) {
        // A number beyond double (1e309) is out_of_range, not parse_error.
        c.fail("", std::string("invalid JSON (") + e.what() + "); expected numbers within double range");
    }
}

/// Mesh files are read by a library that takes any float (1e30, inf); their vertices and lights
/// are held to the same bound as the scene file's own numbers, after every transform.
void checkImportedBounds(const Ctx& c, const Scene& scene) {
    for (const TriangleMesh& m : scene.meshes)
        for (size_t v = 0; v < m.positions.size(); ++v)
            if (!coordinateOk(m.positions[v])) {
                const glm::vec3 p = m.positions[v];
                c.fail(m.source, "vertex " + std::to_string(v) + " at (" + fmtNumber(p.x) + ", " +
                                     fmtNumber(p.y) + ", " + fmtNumber(p.z) +
                                     ") after the transforms: " + coordinateExpectation());
            }
    for (size_t k = 0; k < scene.lights.size(); ++k)
        if (!coordinateOk(scene.lights[k].position) || !coordinateOk(scene.lights[k].corner) ||
            !std::isfinite(glm::dot(scene.lights[k].intensity + scene.lights[k].radiance, glm::vec3(1.0f))))
            c.fail("lights", "light " + std::to_string(k) + " (with the mesh files' lights): " +
                                 coordinateExpectation() + " and finite intensities");
}

Scene readScene(const Ctx& base, const json& root) {
    Ctx c = base;
    Scene scene;
    checkObject(c, root, "",
                {"name", "notes", "scale", "materials", "shapes", "lights", "sky", "grid", "render",
                 "placement", "importance", "exclude", "only_importance", "cluster_scale", "player_starts",
                 "existing_probes"});
    if (auto* s = find(root, "scale"))
        c.scale = float(numberIn(c, *s, "scale", 0.0, std::numeric_limits<double>::infinity(), true));
    if (auto* n = find(root, "name")) scene.name = string(c, *n, "name");
    if (auto* n = find(root, "notes")) {
        if (n->is_array()) {
            for (size_t k = 0; k < n->size(); ++k)
                string(c, (*n)[k], item("notes", k));
        } else {
            string(c, *n, "notes");
        }
    }

    // Step 1: materials, then the geometry that names them.
    Materials mats{&scene.materials, {}};
    if (auto* m = find(root, "materials")) readMaterials(c, *m, mats);
    if (auto* s = find(root, "shapes"))
        for (size_t k = 0; k < array(c, *s, "shapes").size(); ++k)
            readShape(c, (*s)[k], item("shapes", k), scene, mats);
    if (auto* l = find(root, "lights"))
        for (size_t k = 0; k < array(c, *l, "lights").size(); ++k)
            readLight(c, (*l)[k], item("lights", k), scene);
    checkImportedBounds(c, scene);
    if (auto* s = find(root, "sky")) {
        checkObject(c, *s, "sky", {"radiance"});
        if (auto* r = find(*s, "radiance")) scene.sky = colour(c, *r, "sky.radiance");
    }

    // Step 2: the grid; its box defaults to the geometry's bounds, half a spacing inside.
    GridSpec& g = scene.grid;
    const json* gj = find(root, "grid");
    if (gj)
        checkObject(c, *gj, "grid", {"min", "max", "spacing", "dims", "min_clearance", "max_above_floor"});
    const json empty = json::object();
    const json& gr = gj ? *gj : empty;
    if (auto* s = find(gr, "spacing")) {
        // Positive as given; after the scale, the range of --spacing (core/ranges.hpp).
        const double given = numberIn(c, *s, "grid.spacing", 0.0, ranges::inf, true);
        if (!ranges::spacing.contains(c.scale * given))
            c.fail("grid.spacing", "expected " + ranges::spacing.expected() +
                                       " (metres, after the scene's scale), got " + s->dump());
        g.spacing = float(c.scale * given);
    }
    if (auto* d = find(gr, "dims")) {
        if (g.spacing) c.fail("grid", "give either spacing or dims, not both");
        if (!d->is_array() || d->size() != 3)
            c.fail("grid.dims", "expected an array of 3 integers, got " + describe(*d));
        glm::ivec3 dims;
        for (int k = 0; k < 3; ++k)
            dims[k] = int(integer(c, (*d)[k], item("grid.dims", k), 1, 100000));
        g.dims = dims;
    }
    if (!g.spacing && !g.dims) g.spacing = 0.5f;
    if (auto* cl = find(gr, "min_clearance"))
        g.minClearance = c.scale * float(numberIn(c, *cl, "grid.min_clearance", 0.0, kMaxCoordinate));
    if (auto* mf = find(gr, "max_above_floor"))
        g.maxAboveFloor =
            c.scale * float(numberIn(c, *mf, "grid.max_above_floor", 0.0, kMaxCoordinate, true));
    const json* gmin = find(gr, "min");
    const json* gmax = find(gr, "max");
    if (gmin) g.min = position(c, *gmin, "grid.min");
    if (gmax) g.max = position(c, *gmax, "grid.max");
    if (!gmin || !gmax) {
        glm::vec3 lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
        for (auto& m : scene.meshes)
            for (auto& p : m.positions) {
                lo = glm::min(lo, p);
                hi = glm::max(hi, p);
            }
        if (lo.x > hi.x)
            c.fail(gmin ? "grid.max" : "grid.min",
                   "required when the scene has no geometry (expected an array of 3 numbers)");
        float inset = g.spacing ? 0.5f * *g.spacing : 0.25f;
        if (!gmin) g.min = glm::min(lo + inset, 0.5f * (lo + hi));
        if (!gmax) g.max = glm::max(hi - inset, 0.5f * (lo + hi));
    }
    for (int k = 0; k < 3; ++k)
        if (!(g.min[k] <= g.max[k])) c.fail("grid", "expected min <= max on every axis");

    // Step 3: render and placement settings.
    if (auto* r = find(root, "render")) {
        checkObject(c, *r, "render", {"resolution", "spp", "bounces", "seed", "bake_spp", "bake_bounces"});
        if (auto* res = find(*r, "resolution")) {
            if (!res->is_array() || res->size() != 2)
                c.fail("render.resolution",
                       "expected an array of 2 integers [width, height], got " + describe(*res));
            scene.render.width = int(integer(c, (*res)[0], "render.resolution[0]", ranges::resolution));
            scene.render.height = int(integer(c, (*res)[1], "render.resolution[1]", ranges::resolution));
        }
        if (auto* s = find(*r, "spp")) scene.render.spp = int(integer(c, *s, "render.spp", ranges::spp));
        if (auto* b = find(*r, "bounces"))
            scene.render.bounces = int(integer(c, *b, "render.bounces", ranges::bounces));
        if (auto* s = find(*r, "bake_spp"))
            scene.render.bakeSpp = int(integer(c, *s, "render.bake_spp", ranges::spp));
        if (auto* b = find(*r, "bake_bounces"))
            scene.render.bakeBounces = int(integer(c, *b, "render.bake_bounces", ranges::bounces));
        if (auto* s = find(*r, "seed")) {
            if (!s->is_number_integer() ||
                (s->is_number_integer() && !s->is_number_unsigned() && s->get<int64_t>() < 0))
                c.fail("render.seed", "expected a non-negative integer, got " + describe(*s));
            scene.render.seed = s->get<uint64_t>();
        }
    }
    if (auto* p = find(root, "placement")) {
        checkObject(c, *p, "placement", {"aggressiveness", "max_probes"});
        if (auto* a = find(*p, "aggressiveness"))
            scene.placement.aggressiveness =
                float(numberIn(c, *a, "placement.aggressiveness", ranges::aggressiveness));
        if (auto* m = find(*p, "max_probes"); m && !m->is_null())
            scene.placement.maxProbes = int(integer(c, *m, "placement.max_probes", ranges::maxProbes));
    }

    // Step 4: control volumes and points.
    if (auto* v = find(root, "importance")) {
        for (size_t k = 0; k < array(c, *v, "importance").size(); ++k) {
            std::string p = item("importance", k);
            checkObject(c, (*v)[k], p, {"min", "max", "weight"});
            ImportanceVolume iv{box(c, (*v)[k], p), 1.0f};
            if (auto* w = find((*v)[k], "weight"))
                iv.weight = float(
                    numberIn(c, *w, child(p, "weight"), 0.0, std::numeric_limits<double>::infinity(), true));
            scene.importance.push_back(iv);
        }
    }
    if (auto* v = find(root, "exclude")) {
        for (size_t k = 0; k < array(c, *v, "exclude").size(); ++k) {
            checkObject(c, (*v)[k], item("exclude", k), {"min", "max"});
            scene.exclude.push_back(box(c, (*v)[k], item("exclude", k)));
        }
    }
    if (auto* o = find(root, "only_importance")) scene.onlyImportance = boolean(c, *o, "only_importance");
    if (scene.onlyImportance && scene.importance.empty())
        c.fail("only_importance", "is true but the scene has no importance volumes");
    if (auto* v = find(root, "cluster_scale")) {
        for (size_t k = 0; k < array(c, *v, "cluster_scale").size(); ++k) {
            std::string p = item("cluster_scale", k);
            checkObject(c, (*v)[k], p, {"min", "max", "scale"});
            ClusterScaleVolume cs{box(c, (*v)[k], p), 1.0f};
            if (auto* s = find((*v)[k], "scale"))
                cs.scale = float(
                    numberIn(c, *s, child(p, "scale"), 0.0, std::numeric_limits<double>::infinity(), true));
            scene.clusterScale.push_back(cs);
        }
    }
    if (auto* v = find(root, "player_starts")) scene.playerStarts = points(c, *v, "player_starts");
    if (auto* v = find(root, "existing_probes")) readExistingProbes(c, *v, scene);
    return scene;
}

} // namespace

Scene loadSceneText(const std::string& text, const std::filesystem::path& baseDir, const std::string& label,
                    SceneWarnings* warnings) {
    Ctx c{label, baseDir, warnings, 1.0f};
    json root = parseStrict(c, text);
    Scene scene = readScene(c, root);
    if (scene.name.empty()) {
        std::string stem = fs::path(label).stem().string();
        scene.name = stem.empty() ? "scene" : stem;
    }
    return scene;
}

Scene loadScene(const std::filesystem::path& file, SceneWarnings* warnings) {
    std::error_code ec;
    if (!fs::is_regular_file(file, ec)) throw InputError(file.string() + ": scene file not found");
    std::ifstream in(file, std::ios::binary);
    if (!in) throw InputError(file.string() + ": cannot open the scene file");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    fs::path dir = file.parent_path();
    Scene scene = loadSceneText(text, dir.empty() ? fs::path(".") : dir, file.string(), warnings);
    if (scene.name.empty() || scene.name == "scene") scene.name = file.stem().string();
    scene.file = fs::absolute(file, ec);
    if (ec) scene.file = file;
    return scene;
}

std::vector<MeshFileShape> meshFileShapes(const Scene& scene) {
    std::string text, label;
    fs::path dir;
    if (!scene.file.empty()) {
        std::ifstream in(scene.file, std::ios::binary);
        if (!in) throw InputError(scene.file.string() + ": cannot open the scene file");
        text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
        label = scene.file.string();
        dir = scene.file.parent_path();
    } else {
        auto it = embeddedScenes().find(scene.name + ".json");
        if (it == embeddedScenes().end()) return {};
        text = it->second;
        label = it->first + " (embedded)";
        dir = shippedScenesDir();
    }
    SceneWarnings ignored;
    Ctx c{label, dir.empty() ? fs::path(".") : dir, &ignored, 1.0f};
    const json root = parseStrict(c, text);
    if (auto* s = find(root, "scale"))
        c.scale = float(numberIn(c, *s, "scale", 0.0, std::numeric_limits<double>::infinity(), true));
    std::vector<MeshFileShape> out;
    if (auto* s = find(root, "shapes"))
        for (size_t k = 0; k < array(c, *s, "shapes").size(); ++k) {
            const json& shape = (*s)[k];
            if (shape.is_object() && shape.contains("type") && shape["type"] == "mesh")
                out.push_back(meshShape(c, shape, item("shapes", k)));
        }
    return out;
}

void requireTextures(const Scene& scene) {
    if (scene.textureProblems.empty()) return;
    std::string list;
    for (const std::string& p : scene.textureProblems)
        list += (list.empty() ? "" : "; ") + p;
    const std::string where = scene.file.empty() ? scene.name : scene.file.string();
    throw InputError(where + ": --strict-textures: " + std::to_string(scene.textureProblems.size()) +
                     " texture(s) cannot be used: " + list);
}

std::vector<std::string> embeddedSceneNames() {
    std::vector<std::string> names;
    for (auto& [file, text] : embeddedScenes())
        names.push_back(fs::path(file).stem().string());
    return names;
}

Scene loadEmbeddedScene(const std::string& name, SceneWarnings* warnings) {
    std::string file =
        name.size() > 5 && name.compare(name.size() - 5, 5, ".json") == 0 ? name : name + ".json";
    auto& all = embeddedScenes();
    auto it = all.find(file);
    if (it == all.end()) {
        std::string known;
        for (auto& n : embeddedSceneNames())
            known += (known.empty() ? "" : ", ") + n;
        throw InputError("no built-in scene named \"" + name + "\" (built in: " + known + ")");
    }
    return loadSceneText(it->second, shippedScenesDir(), file + " (embedded)", warnings);
}

} // namespace pp
