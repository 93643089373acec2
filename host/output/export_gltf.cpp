// glTF 2.0: the level (metres, +Y up: glTF's own frame) and a node per probe carrying the probe in
// `extras.probeplace` (docs/export.md), which every glTF tool keeps. A scene mesh read from a glTF
// file is that file's own scene, merged in whole (output/gltf_merge.*: meshes, UVs, materials,
// textures, images) under a node with the scene file's transform; shapes and other mesh files are
// their triangles as loaded, one glTF material per scene material. A .gltf holds its buffer inline
// as a data URI, so it is one file; a .glb is the same JSON with the buffer as its binary chunk.
#include <algorithm>
#include <cstring>
#include <map>

#include <nlohmann/json.hpp>

#include "core/file_names.hpp"
#include "output/export.hpp"
#include "output/gltf_merge.hpp"
#include "scene/mesh_files.hpp"

namespace pp {
namespace {

using nlohmann::json;

constexpr int kFloat = 5126, kUint = 5125, kArrayBuffer = 34962, kElementBuffer = 34963;

std::string base64(const std::string& bytes) {
    static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string o;
    o.reserve((bytes.size() + 2) / 3 * 4);
    for (size_t i = 0; i < bytes.size(); i += 3) {
        const uint32_t a = uint8_t(bytes[i]), b = i + 1 < bytes.size() ? uint8_t(bytes[i + 1]) : 0,
                       c = i + 2 < bytes.size() ? uint8_t(bytes[i + 2]) : 0, n = a << 16 | b << 8 | c;
        o += k[n >> 18 & 63];
        o += k[n >> 12 & 63];
        o += i + 1 < bytes.size() ? k[n >> 6 & 63] : '=';
        o += i + 2 < bytes.size() ? k[n & 63] : '=';
    }
    return o;
}

/// A relative file name as a URI reference: RFC 3986 unreserved characters and '/' stay.
std::string uriOf(const std::string& path) {
    std::string o;
    for (unsigned char c : path) {
        if (std::isalnum(c) || std::strchr("-._~/", c)) {
            o += char(c);
        } else {
            char b[4];
            std::snprintf(b, sizeof b, "%%%02X", c);
            o += b;
        }
    }
    return o;
}

json vec(glm::vec3 v) {
    return {v.x, v.y, v.z};
}

json boxJson(const Box& b) {
    return {{"min", vec(b.min)}, {"max", vec(b.max)}};
}

/// Appends a view of `data` to the buffer (4-byte aligned) and an accessor over it.
class Buffer {
  public:
    int add(json& doc, const void* data, size_t bytes, int target, int componentType, size_t count,
            const char* type, const json& min = nullptr, const json& max = nullptr) {
        while (bin.size() % 4)
            bin += '\0';
        doc["bufferViews"].push_back(
            {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", bytes}, {"target", target}});
        bin.append(static_cast<const char*>(data), bytes);
        json a = {{"bufferView", doc["bufferViews"].size() - 1},
                  {"componentType", componentType},
                  {"count", count},
                  {"type", type}};
        if (!min.is_null()) a["min"] = min, a["max"] = max;
        doc["accessors"].push_back(a);
        return int(doc["accessors"].size() - 1);
    }
    std::string bin;
};

json material(const Material& m) {
    json j = {{"name", m.name},
              {"pbrMetallicRoughness",
               {{"baseColorFactor", {m.albedo.x, m.albedo.y, m.albedo.z, 1.0}},
                {"metallicFactor", 0.0},
                {"roughnessFactor", 1.0}}}};
    const float peak = std::max({m.emission.x, m.emission.y, m.emission.z});
    if (peak > 0) {
        // emissiveFactor is at most 1 per channel; the strength extension carries the rest.
        j["emissiveFactor"] = vec(m.emission / peak);
        if (peak != 1) j["extensions"] = {{"KHR_materials_emissive_strength", {{"emissiveStrength", peak}}}};
    }
    return j;
}

/// The glTF file a scene mesh was read from, when the export carries that file itself: a .gltf or
/// .glb that the scene file did not turn inside out (a node transform cannot say that in glTF).
const MeshFileShape* carriedFile(const TriangleMesh& m, const std::vector<MeshFileShape>& files) {
    for (const MeshFileShape& f : files) {
        if (m.source != f.field + " (" + f.file.filename().string() + ")") continue;
        const std::string ext = lowerExtension(f.file);
        return (ext == ".gltf" || ext == ".glb") && !f.flipWinding ? &f : nullptr;
    }
    return nullptr;
}

/// One glTF mesh per scene mesh, one primitive per material it uses, or the glTF file it came
/// from; returns the level's nodes.
json levelMeshes(json& doc, Buffer& buf, const Scene& scene) {
    json nodes = json::array();
    std::map<uint32_t, int> materials; // scene material -> glTF material
    const std::vector<MeshFileShape> files = meshFileShapes(scene);
    for (const TriangleMesh& m : scene.meshes) {
        if (const MeshFileShape* f = carriedFile(m, files)) {
            nodes.push_back(mergeGltfFile(doc, buf.bin, f->file, f->transform, m.source));
            continue;
        }
        if (m.triangles.empty()) continue;
        glm::vec3 lo = m.positions.front(), hi = lo;
        for (const glm::vec3& p : m.positions)
            lo = glm::min(lo, p), hi = glm::max(hi, p);
        const int pos = buf.add(doc, m.positions.data(), m.positions.size() * 12, kArrayBuffer, kFloat,
                                m.positions.size(), "VEC3", vec(lo), vec(hi));
        int nrm = -1;
        if (m.normals.size() == m.positions.size())
            nrm = buf.add(doc, m.normals.data(), m.normals.size() * 12, kArrayBuffer, kFloat,
                          m.normals.size(), "VEC3");
        std::map<uint32_t, std::vector<uint32_t>> byMaterial;
        for (size_t t = 0; t < m.triangles.size(); ++t) {
            const uint32_t id = t < m.materialIds.size() ? m.materialIds[t] : 0;
            auto& idx = byMaterial[id];
            idx.insert(idx.end(), {m.triangles[t].x, m.triangles[t].y, m.triangles[t].z});
        }
        json prims = json::array();
        for (const auto& [id, idx] : byMaterial) {
            if (!materials.count(id) && id < scene.materials.size()) {
                doc["materials"].push_back(material(scene.materials[id]));
                materials[id] = int(doc["materials"].size() - 1);
            }
            json prim = {{"attributes", {{"POSITION", pos}}},
                         {"indices", buf.add(doc, idx.data(), idx.size() * 4, kElementBuffer, kUint,
                                             idx.size(), "SCALAR")},
                         {"mode", 4}};
            if (nrm >= 0) prim["attributes"]["NORMAL"] = nrm;
            if (materials.count(id)) prim["material"] = materials[id];
            prims.push_back(prim);
        }
        doc["meshes"].push_back({{"name", m.source}, {"primitives", prims}});
        doc["nodes"].push_back({{"name", m.source}, {"mesh", doc["meshes"].size() - 1}});
        nodes.push_back(doc["nodes"].size() - 1);
    }
    return nodes;
}

json probeNode(const ProbesFile& f, const ProbeRecord& p, const std::filesystem::path& outFolder) {
    char name[32];
    std::snprintf(name, sizeof name, "Probe_%03d", p.id);
    json baked = nullptr;
    if (!p.baked.empty()) {
        const std::filesystem::path exr = f.folder() / p.baked;
        baked = uriOf(std::filesystem::absolute(exr)
                          .lexically_relative(std::filesystem::absolute(outFolder))
                          .generic_string());
    }
    return {{"name", name},
            {"translation", vec(p.position)},
            {"extras",
             {{"probeplace",
               {{"id", p.id},
                {"source", p.source},
                {"position", vec(p.position)},
                {"projection", boxJson(p.projection)},
                {"projection_fitted", p.fittedProjection},
                {"influence", boxJson(p.influence)},
                {"baked", baked}}}}}};
}

std::string glb(const std::string& text, std::string bin) {
    std::string js = text;
    while (js.size() % 4)
        js += ' ';
    while (bin.size() % 4)
        bin += '\0';
    std::string o;
    const auto u32 = [&](uint32_t v) { o.append(reinterpret_cast<const char*>(&v), 4); };
    u32(0x46546C67); // "glTF", little-endian like the rest
    u32(2);
    u32(uint32_t(12 + 8 + js.size() + (bin.empty() ? 0 : 8 + bin.size())));
    u32(uint32_t(js.size()));
    u32(0x4E4F534A); // JSON
    o += js;
    if (!bin.empty()) {
        u32(uint32_t(bin.size()));
        u32(0x004E4942); // BIN
        o += bin;
    }
    return o;
}

} // namespace

std::string gltfFile(const ProbesFile& f, const Scene* scene, const std::filesystem::path& out, bool binary) {
    json doc = {{"asset", {{"version", "2.0"}, {"generator", "probeplace " PROBEPLACE_VERSION}}},
                {"scene", 0},
                {"nodes", json::array()}};
    Buffer buf;
    json roots = json::array();
    if (scene) {
        const json level = levelMeshes(doc, buf, *scene);
        if (!level.empty()) {
            doc["nodes"].push_back({{"name", "Level"}, {"children", level}});
            roots.push_back(doc["nodes"].size() - 1);
        }
    }
    json probes = json::array();
    const std::filesystem::path folder = out.parent_path().empty() ? "." : out.parent_path();
    for (const ProbeRecord& p : f.probes) {
        doc["nodes"].push_back(probeNode(f, p, folder));
        probes.push_back(doc["nodes"].size() - 1);
    }
    json group = {{"name", "ReflectionProbes"}, {"extras", {{"probeplace", {{"scene", f.sceneName}}}}}};
    if (!probes.empty()) group["children"] = probes;
    doc["nodes"].push_back(group);
    roots.push_back(doc["nodes"].size() - 1);
    doc["scenes"] = {{{"name", f.sceneName}, {"nodes", roots}}};
    if (doc.contains("materials"))
        for (const json& m : doc["materials"])
            if (m.contains("extensions") && m["extensions"].contains("KHR_materials_emissive_strength"))
                useGltfExtension(doc, "KHR_materials_emissive_strength");
    if (!buf.bin.empty()) {
        json b = {{"byteLength", buf.bin.size()}};
        if (!binary) b["uri"] = "data:application/octet-stream;base64," + base64(buf.bin);
        doc["buffers"] = {b};
    }
    return binary ? glb(doc.dump(), buf.bin) : doc.dump(1) + "\n";
}

} // namespace pp
