// glTF 2.0 from quads and materials; see gltf_writer.hpp.
#include "scene/gltf_writer.hpp"

#include <cstring>
#include <map>

#include <nlohmann/json.hpp>

namespace pp::gltf {
namespace {

using Json = nlohmann::ordered_json;

std::string base64(const std::vector<unsigned char>& in) {
    static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    size_t i = 0;
    for (; i + 2 < in.size(); i += 3) {
        const unsigned v = (in[i] << 16) | (in[i + 1] << 8) | in[i + 2];
        out += {t[v >> 18], t[(v >> 12) & 63], t[(v >> 6) & 63], t[v & 63]};
    }
    if (i + 1 == in.size()) {
        const unsigned v = in[i] << 16;
        out += {t[v >> 18], t[(v >> 12) & 63], '=', '='};
    } else if (i + 2 == in.size()) {
        const unsigned v = (in[i] << 16) | (in[i + 1] << 8);
        out += {t[v >> 18], t[(v >> 12) & 63], t[(v >> 6) & 63], '='};
    }
    return out;
}

template <typename T> void append(std::vector<unsigned char>& buf, const T* data, size_t count) {
    const auto* p = reinterpret_cast<const unsigned char*>(data);
    buf.insert(buf.end(), p, p + count * sizeof(T));
    while (buf.size() % 4)
        buf.push_back(0);
}

Json textureInfo(const TextureRef& t, std::map<std::pair<int, int>, int>& textures, Json& texArray) {
    auto key = std::make_pair(t.image, t.wrap);
    auto it = textures.find(key);
    if (it == textures.end()) {
        // One sampler per texture keeps the file simple; sampler k belongs to texture k.
        it = textures.emplace(key, int(texArray.size())).first;
        texArray.push_back(Json{{"source", t.image}, {"sampler", it->second}});
    }
    return Json{{"index", it->second}, {"texCoord", t.texCoord}};
}

/// The JSON and the binary buffer; embedImages puts the images into the buffer.
Json build(const Document& doc, bool embedImages, std::vector<unsigned char>& bin) {
    Json accessors = Json::array(), views = Json::array(), primitives = Json::array();
    auto view = [&](size_t offset, size_t length, int target) {
        Json v{{"buffer", 0}, {"byteOffset", offset}, {"byteLength", length}};
        if (target) v["target"] = target;
        views.push_back(v);
        return int(views.size() - 1);
    };
    for (size_t m = 0; m < doc.materials.size(); ++m) {
        std::vector<glm::vec3> pos, nrm;
        std::vector<glm::vec2> uv0, uv1;
        std::vector<uint32_t> idx;
        for (const Quad& q : doc.quads) {
            if (q.material != int(m)) continue;
            const uint32_t b = uint32_t(pos.size());
            const glm::vec3 n = glm::normalize(glm::cross(q.u, q.v));
            const glm::vec3 ps[4] = {q.corner, q.corner + q.u, q.corner + q.u + q.v, q.corner + q.v};
            const glm::vec2 ts[4] = {{0, 0}, {q.uvScale.x, 0}, q.uvScale, {0, q.uvScale.y}};
            for (int k = 0; k < 4; ++k) {
                pos.push_back(ps[k]);
                nrm.push_back(n);
                uv0.push_back(ts[k]);
                uv1.push_back(2.0f * ts[k]);
            }
            idx.insert(idx.end(), {b, b + 1, b + 2, b, b + 2, b + 3});
        }
        if (idx.empty()) continue;
        glm::vec3 lo = pos[0], hi = pos[0];
        for (auto& p : pos)
            lo = glm::min(lo, p), hi = glm::max(hi, p);
        Json attrs;
        auto addAccessor = [&](const void* data, size_t bytes, size_t count, const char* type, int comp,
                               int target) {
            const size_t off = bin.size();
            append(bin, static_cast<const unsigned char*>(data), bytes);
            accessors.push_back(Json{{"bufferView", view(off, bytes, target)},
                                     {"componentType", comp},
                                     {"count", count},
                                     {"type", type}});
            return int(accessors.size() - 1);
        };
        const int pa = addAccessor(pos.data(), pos.size() * 12, pos.size(), "VEC3", 5126, 34962);
        accessors[size_t(pa)]["min"] = Json::array({lo.x, lo.y, lo.z});
        accessors[size_t(pa)]["max"] = Json::array({hi.x, hi.y, hi.z});
        attrs["POSITION"] = pa;
        attrs["NORMAL"] = addAccessor(nrm.data(), nrm.size() * 12, nrm.size(), "VEC3", 5126, 34962);
        attrs["TEXCOORD_0"] = addAccessor(uv0.data(), uv0.size() * 8, uv0.size(), "VEC2", 5126, 34962);
        attrs["TEXCOORD_1"] = addAccessor(uv1.data(), uv1.size() * 8, uv1.size(), "VEC2", 5126, 34962);
        const int ia = addAccessor(idx.data(), idx.size() * 4, idx.size(), "SCALAR", 5125, 34963);
        primitives.push_back(Json{{"attributes", attrs}, {"indices", ia}, {"material", int(m)}});
    }
    Json images = Json::array();
    for (const Image& im : doc.images) {
        if (embedImages) {
            const size_t off = bin.size();
            append(bin, im.bytes.data(), im.bytes.size());
            images.push_back(Json{{"bufferView", view(off, im.bytes.size(), 0)}, {"mimeType", "image/png"}});
        } else {
            images.push_back(Json{{"uri", im.uri}});
        }
    }
    std::map<std::pair<int, int>, int> textureOf;
    Json textures = Json::array(), materials = Json::array();
    for (const Material& m : doc.materials) {
        Json pbr{{"baseColorFactor", Json::array({m.baseColorFactor.x, m.baseColorFactor.y,
                                                  m.baseColorFactor.z, m.baseColorFactor.w})},
                 {"metallicFactor", 0.0},
                 {"roughnessFactor", 1.0}};
        if (m.baseColorTexture.image >= 0)
            pbr["baseColorTexture"] = textureInfo(m.baseColorTexture, textureOf, textures);
        Json j{{"name", m.name}, {"pbrMetallicRoughness", pbr}};
        j["emissiveFactor"] = Json::array({m.emissiveFactor.x, m.emissiveFactor.y, m.emissiveFactor.z});
        if (m.emissiveTexture.image >= 0)
            j["emissiveTexture"] = textureInfo(m.emissiveTexture, textureOf, textures);
        j["alphaMode"] = m.alphaMode;
        if (m.alphaMode == "MASK") j["alphaCutoff"] = m.alphaCutoff;
        j["doubleSided"] = true;
        materials.push_back(j);
    }
    Json samplers = Json::array();
    for (auto& t : textures) {
        int wrap = 10497;
        for (auto& [key, index] : textureOf)
            if (index == int(samplers.size())) wrap = key.second;
        samplers.push_back(Json{{"magFilter", 9729}, {"minFilter", 9987}, {"wrapS", wrap}, {"wrapT", wrap}});
        (void)t;
    }
    Json root{{"asset", Json{{"version", "2.0"}, {"generator", "probeplace"}}},
              {"scene", 0},
              {"scenes", Json::array({Json{{"nodes", Json::array({0})}}})},
              {"nodes", Json::array({Json{{"mesh", 0}}})},
              {"meshes", Json::array({Json{{"primitives", primitives}}})},
              {"accessors", accessors},
              {"bufferViews", views},
              {"materials", materials}};
    if (!images.empty()) {
        root["images"] = images;
        root["textures"] = textures;
        root["samplers"] = samplers;
    }
    return root;
}

} // namespace

std::string toGltf(const Document& doc) {
    std::vector<unsigned char> bin;
    Json root = build(doc, false, bin);
    root["buffers"] = Json::array(
        {Json{{"byteLength", bin.size()}, {"uri", "data:application/octet-stream;base64," + base64(bin)}}});
    return root.dump(1) + "\n";
}

std::vector<unsigned char> toGlb(const Document& doc) {
    std::vector<unsigned char> bin;
    Json root = build(doc, true, bin);
    root["buffers"] = Json::array({Json{{"byteLength", bin.size()}}});
    std::string text = root.dump();
    while (text.size() % 4)
        text += ' ';
    std::vector<unsigned char> out;
    auto u32 = [&](uint32_t v) { append(out, &v, 1); };
    u32(0x46546C67u); // "glTF"
    u32(2);
    u32(uint32_t(12 + 8 + text.size() + 8 + bin.size()));
    u32(uint32_t(text.size()));
    u32(0x4E4F534Au); // "JSON"
    out.insert(out.end(), text.begin(), text.end());
    u32(uint32_t(bin.size()));
    u32(0x004E4942u); // "BIN\0"
    out.insert(out.end(), bin.begin(), bin.end());
    return out;
}

} // namespace pp::gltf
