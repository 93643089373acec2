// A glTF file merged into the glTF export; see gltf_merge.hpp. Each step is one function: reading
// the file (JSON or GLB chunks), the bytes a URI names, shifting the indices of each array's
// entries by where that array starts in the export, and moving the buffers and images into the
// export's buffer.
#include "output/gltf_merge.hpp"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <iterator>

#include "core/errors.hpp"

namespace pp {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

/// The parsed file and its GLB binary chunk (empty for a .gltf).
struct Source {
    fs::path file;
    json doc;
    std::string glbBin;

    [[noreturn]] void fail(const std::string& field, const std::string& what) const {
        throw InputError(file.string() + ": " + field + ": " + what);
    }
};

std::string readBytes(const fs::path& file, bool& ok) {
    std::ifstream in(file, std::ios::binary);
    ok = bool(in);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

uint32_t u32At(const std::string& b, size_t at) {
    uint32_t v = 0;
    std::memcpy(&v, b.data() + at, 4);
    return v;
}

/// GLB: a 12-byte header, then chunks of (length, type, data): JSON first, BIN optional.
void readGlb(Source& s, const std::string& bytes) {
    if (bytes.size() < 20 || u32At(bytes, 4) != 2)
        s.fail("header", "a GLB that is not glTF 2.0 (expected version 2 and a JSON chunk)");
    for (size_t at = 12; at + 8 <= bytes.size();) {
        const size_t len = u32At(bytes, at), type = u32At(bytes, at + 4);
        if (at + 8 + len > bytes.size())
            s.fail("chunk at byte " + std::to_string(at), "runs past the file's end");
        if (type == 0x4E4F534Au && s.doc.is_null()) s.doc = json::parse(bytes.substr(at + 8, len));
        if (type == 0x004E4942u && s.glbBin.empty()) s.glbBin = bytes.substr(at + 8, len);
        at += 8 + len;
    }
    if (s.doc.is_null()) s.fail("JSON chunk", "missing; expected a GLB whose first chunk is JSON");
}

Source readSource(const fs::path& file) {
    Source s{file, json(), ""};
    bool ok = false;
    const std::string bytes = readBytes(file, ok);
    if (!ok) throw InputError(file.string() + ": cannot be read; expected the glTF file the scene names");
    try {
        if (bytes.compare(0, 4, "glTF") == 0)
            readGlb(s, bytes);
        else
            s.doc = json::parse(bytes);
    } catch (const json::exception& e) {
        s.fail("JSON", std::string("not valid JSON (") + e.what() + ")");
    }
    if (!s.doc.is_object()) s.fail("JSON", "expected a glTF object");
    return s;
}

std::string base64Decode(const std::string& text) {
    std::string out;
    uint32_t acc = 0;
    int bits = 0;
    for (unsigned char c : text) {
        int v;
        if (c >= 'A' && c <= 'Z')
            v = c - 'A';
        else if (c >= 'a' && c <= 'z')
            v = c - 'a' + 26;
        else if (c >= '0' && c <= '9')
            v = c - '0' + 52;
        else if (c == '+' || c == '-')
            v = 62;
        else if (c == '/' || c == '_')
            v = 63;
        else
            continue; // padding and whitespace
        acc = acc << 6 | uint32_t(v);
        bits += 6;
        if (bits >= 8) {
            bits -= 8;
            out += char(acc >> bits & 0xFF);
        }
    }
    return out;
}

std::string percentDecode(const std::string& uri) {
    std::string out;
    for (size_t i = 0; i < uri.size(); ++i) {
        if (uri[i] == '%' && i + 2 < uri.size() && std::isxdigit(uint8_t(uri[i + 1])) &&
            std::isxdigit(uint8_t(uri[i + 2]))) {
            out += char(std::stoi(uri.substr(i + 1, 2), nullptr, 16));
            i += 2;
        } else {
            out += uri[i];
        }
    }
    return out;
}

/// The bytes a buffer's or image's `uri` names: a base64 data: URI, or a file beside the source.
std::string uriBytes(const Source& s, const std::string& uri, const std::string& field) {
    if (uri.rfind("data:", 0) == 0) {
        const size_t comma = uri.find(',');
        if (comma == std::string::npos || uri.rfind(";base64", comma) == std::string::npos)
            s.fail(field, "a data: URI that is not base64; expected data:...;base64,...");
        return base64Decode(uri.substr(comma + 1));
    }
    const fs::path file = s.file.parent_path() / fs::path(percentDecode(uri));
    bool ok = false;
    std::string bytes = readBytes(file, ok);
    if (!ok)
        s.fail(field, "'" + uri + "' names " + file.lexically_normal().string() + ", which cannot be read");
    return bytes;
}

/// Adds `by` to obj[key] when it is an index.
void shift(json& obj, const char* key, size_t by) {
    auto it = obj.find(key);
    if (it != obj.end() && it->is_number_unsigned()) *it = it->get<size_t>() + by;
}

void shiftEach(json& obj, const char* key, size_t by) {
    auto it = obj.find(key);
    if (it == obj.end()) return;
    for (json& v : *it)
        if (v.is_number_unsigned()) v = v.get<size_t>() + by;
}

/// Where each of the source's arrays starts in the export.
struct Offsets {
    size_t accessors, bufferViews, materials, meshes, nodes, textures, images, samplers, skins, cameras,
        lights;
};

size_t sizeOf(const json& doc, const char* key) {
    return doc.contains(key) && doc[key].is_array() ? doc[key].size() : 0;
}

json& lightsOf(json& doc) {
    return doc["extensions"]["KHR_lights_punctual"]["lights"];
}

size_t lightCount(const json& doc) {
    const json::json_pointer at("/extensions/KHR_lights_punctual/lights");
    return doc.contains(at) && doc.at(at).is_array() ? doc.at(at).size() : 0;
}

/// The array under `key`, or an empty one when there is none (no key is made).
json& arrayOf(json& j, const char* key) {
    static json none;
    none = json::array();
    return j.contains(key) && j[key].is_array() ? j[key] : none;
}

/// Every textureInfo in a material (core and KHR_materials_* alike are keys ending in "Texture").
void shiftTextureInfos(json& j, size_t by) {
    if (!j.is_object() && !j.is_array()) return;
    for (auto it = j.begin(); it != j.end(); ++it) {
        if (j.is_object() && it->is_object() && it.key().size() > 7 &&
            it.key().compare(it.key().size() - 7, 7, "Texture") == 0)
            shift(*it, "index", by);
        shiftTextureInfos(*it, by);
    }
}

void shiftMesh(json& mesh, const Offsets& o) {
    for (json& p : arrayOf(mesh, "primitives")) {
        for (auto& [k, v] : p["attributes"].items())
            if (v.is_number_unsigned()) v = v.get<size_t>() + o.accessors;
        shift(p, "indices", o.accessors);
        shift(p, "material", o.materials);
        if (p.contains("targets"))
            for (json& t : p["targets"])
                for (auto& [k, v] : t.items())
                    if (v.is_number_unsigned()) v = v.get<size_t>() + o.accessors;
        if (p.contains("extensions")) {
            json& e = p["extensions"];
            if (e.contains("KHR_draco_mesh_compression"))
                shift(e["KHR_draco_mesh_compression"], "bufferView", o.bufferViews);
            e.erase("KHR_materials_variants"); // its variant list lives at the root, not carried
        }
    }
}

void shiftNode(json& node, const Offsets& o) {
    shiftEach(node, "children", o.nodes);
    shift(node, "mesh", o.meshes);
    shift(node, "skin", o.skins);
    shift(node, "camera", o.cameras);
    if (node.contains("extensions") && node["extensions"].contains("KHR_lights_punctual"))
        shift(node["extensions"]["KHR_lights_punctual"], "light", o.lights);
}

void shiftTexture(json& t, const Offsets& o) {
    shift(t, "source", o.images);
    shift(t, "sampler", o.samplers);
    if (t.contains("extensions")) // KHR_texture_basisu, EXT_texture_webp, ...: each names an image
        for (auto& [k, e] : t["extensions"].items())
            shift(e, "source", o.images);
}

/// Shifts every index of the source into the export's arrays (buffers excepted: see moveBuffers).
void shiftIndices(json& src, const Offsets& o) {
    const auto each = [&](const char* key, auto&& f) {
        if (src.contains(key))
            for (json& e : src[key])
                f(e);
    };
    each("accessors", [&](json& a) {
        shift(a, "bufferView", o.bufferViews);
        if (a.contains("sparse")) {
            shift(a["sparse"]["indices"], "bufferView", o.bufferViews);
            shift(a["sparse"]["values"], "bufferView", o.bufferViews);
        }
    });
    each("images", [&](json& i) { shift(i, "bufferView", o.bufferViews); });
    each("materials", [&](json& m) { shiftTextureInfos(m, o.textures); });
    each("meshes", [&](json& m) { shiftMesh(m, o); });
    each("nodes", [&](json& n) { shiftNode(n, o); });
    each("textures", [&](json& t) { shiftTexture(t, o); });
    each("skins", [&](json& s) {
        shift(s, "inverseBindMatrices", o.accessors);
        shift(s, "skeleton", o.nodes);
        shiftEach(s, "joints", o.nodes);
    });
    each("animations", [&](json& a) {
        for (json& c : arrayOf(a, "channels"))
            if (c.contains("target")) shift(c["target"], "node", o.nodes);
        for (json& s : arrayOf(a, "samplers")) {
            shift(s, "input", o.accessors);
            shift(s, "output", o.accessors);
        }
    });
}

void align8(std::string& bin) {
    while (bin.size() % 8)
        bin += '\0';
}

/// The source's buffers appended to `bin`; each buffer view then points into the export's buffer 0.
void moveBuffers(const Source& s, json& src, std::string& bin) {
    std::vector<size_t> base;
    const json buffers = src.value("buffers", json::array());
    for (size_t i = 0; i < buffers.size(); ++i) {
        const std::string field = "buffers[" + std::to_string(i) + "]";
        const json& b = buffers[i];
        std::string bytes;
        if (b.contains("uri") && b["uri"].is_string())
            bytes = uriBytes(s, b["uri"].get<std::string>(), field + ".uri");
        else if (i == 0)
            bytes = s.glbBin;
        const size_t length = b.value("byteLength", size_t(0));
        if (bytes.size() < length)
            s.fail(field, "byteLength " + std::to_string(length) + " but " + std::to_string(bytes.size()) +
                              " bytes were found");
        align8(bin);
        base.push_back(bin.size());
        bin.append(bytes, 0, length);
    }
    if (!src.contains("bufferViews")) return;
    for (size_t v = 0; v < src["bufferViews"].size(); ++v) {
        json& view = src["bufferViews"][v];
        const size_t b = view.value("buffer", size_t(-1));
        if (b >= base.size())
            s.fail("bufferViews[" + std::to_string(v) + "].buffer",
                   "expected one of the file's " + std::to_string(base.size()) + " buffers");
        view["buffer"] = 0;
        view["byteOffset"] = base[b] + view.value("byteOffset", size_t(0));
    }
}

/// The MIME type of an encoded image from its first bytes, or "" when it is none glTF names.
std::string mimeOf(const std::string& b) {
    if (b.rfind("\x89PNG", 0) == 0) return "image/png";
    if (b.rfind("\xFF\xD8", 0) == 0) return "image/jpeg";
    if (b.size() > 12 && b.rfind("RIFF", 0) == 0 && b.compare(8, 4, "WEBP") == 0) return "image/webp";
    if (b.rfind("\xABKTX 20\xBB", 0) == 0) return "image/ktx2";
    return "";
}

/// Images the source keeps in files beside it move into the export's buffer (a buffer view and
/// its MIME type), so the export is one file wherever it is written. data: URIs stay as they are.
void embedImages(const Source& s, json& doc, std::string& bin, size_t firstImage) {
    for (size_t i = firstImage; i < sizeOf(doc, "images"); ++i) {
        json& img = doc["images"][i];
        if (!img.contains("uri") || !img["uri"].is_string()) continue;
        const std::string uri = img["uri"].get<std::string>();
        if (uri.rfind("data:", 0) == 0) continue;
        const std::string bytes = uriBytes(s, uri, "images[" + std::to_string(i - firstImage) + "].uri");
        const std::string mime = mimeOf(bytes);
        if (mime.empty()) {
            s.fail("images[" + std::to_string(i - firstImage) + "]",
                   "'" + uri + "' is not a PNG, JPEG, WebP or KTX2 image");
        }
        align8(bin);
        doc["bufferViews"].push_back(
            {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", bytes.size()}});
        bin += bytes;
        img.erase("uri");
        img["bufferView"] = doc["bufferViews"].size() - 1;
        img["mimeType"] = mime;
    }
}

/// The nodes of the source's default scene (else every node no other node holds).
json rootNodes(const json& src, size_t nodeOffset) {
    json roots = json::array();
    const size_t scene = src.value("scene", size_t(0));
    if (src.contains("scenes") && scene < src["scenes"].size()) {
        for (const json& n : src["scenes"][scene].value("nodes", json::array()))
            if (n.is_number_unsigned()) roots.push_back(n.get<size_t>() + nodeOffset);
        return roots;
    }
    std::vector<bool> held(sizeOf(src, "nodes"), false);
    for (const json& n : src.value("nodes", json::array()))
        for (const json& c : n.value("children", json::array()))
            if (c.is_number_unsigned() && c.get<size_t>() < held.size()) held[c.get<size_t>()] = true;
    for (size_t i = 0; i < held.size(); ++i)
        if (!held[i]) roots.push_back(i + nodeOffset);
    return roots;
}

} // namespace

void useGltfExtension(json& doc, const std::string& extension, bool required) {
    for (const char* key : {"extensionsUsed", "extensionsRequired"}) {
        if (std::string(key) == "extensionsRequired" && !required) continue;
        json& list = doc[key];
        if (std::find(list.begin(), list.end(), extension) == list.end()) list.push_back(extension);
    }
}

size_t mergeGltfFile(json& doc, std::string& bin, const fs::path& file, const glm::mat4& transform,
                     const std::string& name) {
    Source s = readSource(file);
    json& src = s.doc;
    const Offsets o{sizeOf(doc, "accessors"), sizeOf(doc, "bufferViews"),
                    sizeOf(doc, "materials"), sizeOf(doc, "meshes"),
                    sizeOf(doc, "nodes"),     sizeOf(doc, "textures"),
                    sizeOf(doc, "images"),    sizeOf(doc, "samplers"),
                    sizeOf(doc, "skins"),     sizeOf(doc, "cameras"),
                    lightCount(doc)};
    const json roots = rootNodes(src, o.nodes);
    shiftIndices(src, o);
    moveBuffers(s, src, bin);
    for (const char* key : {"accessors", "bufferViews", "materials", "meshes", "nodes", "textures", "images",
                            "samplers", "skins", "cameras", "animations"})
        if (src.contains(key))
            for (json& e : src[key])
                doc[key].push_back(std::move(e));
    if (src.contains("extensions") && src["extensions"].contains("KHR_lights_punctual"))
        for (json& l : src["extensions"]["KHR_lights_punctual"].value("lights", json::array()))
            lightsOf(doc).push_back(l);
    embedImages(s, doc, bin, o.images);
    for (const char* key : {"extensionsUsed", "extensionsRequired"})
        for (const json& e : src.value(key, json::array()))
            if (e.is_string() && e != "KHR_materials_variants")
                useGltfExtension(doc, e.get<std::string>(), std::string(key) == "extensionsRequired");

    json node = {{"name", name}, {"children", roots}};
    if (transform != glm::mat4(1.0f)) {
        json m = json::array();
        for (int c = 0; c < 4; ++c) // glTF's matrix is column-major, as glm's
            for (int r = 0; r < 4; ++r)
                m.push_back(transform[c][r]);
        node["matrix"] = m;
    }
    json extras = {{"file", file.filename().string()}};
    if (src.contains("asset") && src["asset"].contains("copyright"))
        extras["copyright"] = src["asset"]["copyright"];
    node["extras"] = {{"probeplace", extras}};
    doc["nodes"].push_back(node);
    return doc["nodes"].size() - 1;
}

} // namespace pp
