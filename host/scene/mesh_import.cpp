// Mesh files through assimp; see mesh_import.hpp. Each step is one function:
// the materials (and which textures are missing), the node tree walked into one
// triangle mesh, normals for vertices that have none, and the file's lights.
#include "scene/mesh_import.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <vector>

#include <assimp/Importer.hpp>
#include <assimp/light.h>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <nlohmann/json.hpp>

#include "core/errors.hpp"
#include "core/file_names.hpp"
#include "core/texture_io.hpp"

namespace pp {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

/// Luminous efficacy used to turn photometric glTF lights (candela, lux) into W/sr and W/m^2:
/// the 683 lm/W of the SI definition, the convention of glTF tools such as Blender's importer.
constexpr double kLumensPerWatt = 683.0;
/// Albedos read from mesh files are clamped to this, so that no surface reflects all it gets.
constexpr float kMaxFileAlbedo = 0.99f;

glm::mat4 toGlm(const aiMatrix4x4& m) {
    // assimp is row-major (a1..a4 is the first row), glm column-major.
    return glm::mat4(m.a1, m.b1, m.c1, m.d1, m.a2, m.b2, m.c2, m.d2, m.a3, m.b3, m.c3, m.d3, m.a4, m.b4, m.c4,
                     m.d4);
}

/// The glTF JSON of a .gltf or .glb file, or null when it cannot be read (assimp then reports why).
json readGltfJson(const fs::path& file) {
    std::ifstream in(file, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    try {
        if (bytes.size() >= 20 && bytes.compare(0, 4, "glTF") == 0) {
            uint32_t len = 0, type = 0;
            std::memcpy(&len, bytes.data() + 12, 4);
            std::memcpy(&type, bytes.data() + 16, 4);
            if (type != 0x4E4F534Au || size_t(len) + 20 > bytes.size()) return nullptr;
            return json::parse(bytes.substr(20, len));
        }
        return json::parse(bytes);
    } catch (const json::exception&) {
        return nullptr;
    }
}

/// What every step needs: the request, the scene it appends to, and the file's glTF JSON.
struct Import {
    const MeshImport& in;
    Scene& scene;
    const MeshWarn& warn;
    bool gltf = false;
    json gltfJson;
    std::string stem; ///< the file's name, for material names and messages
    const aiScene* ai = nullptr;
    std::map<std::string, int32_t> textureIds; ///< name + colour space -> index into Scene::textures
    std::set<std::string> unusable;            ///< textures that could not be used, "file: why"

    [[noreturn]] void fail(const std::string& what) const {
        throw InputError(in.label + ": " + in.field + ": " + what);
    }
};

/// The emissive strength of glTF material i (KHR_materials_emissive_strength), or `strength`.
float gltfEmissiveStrength(const Import& im, size_t i, float strength) {
    const json& gm = im.gltfJson["materials"][i];
    if (gm.is_object() && gm.contains("extensions") && gm["extensions"].is_object()) {
        const json& ext = gm["extensions"];
        auto es = ext.find("KHR_materials_emissive_strength");
        if (es != ext.end() && es->is_object() && es->contains("emissiveStrength") &&
            (*es)["emissiveStrength"].is_number())
            strength = (*es)["emissiveStrength"].get<float>();
    }
    return strength;
}

/// Texture coordinate sets read from a file (glTF TEXCOORD_0..3).
constexpr unsigned kMaxTexcoordSets = 4;

/// Textures larger than this on a side are refused before any pixel is decoded.
constexpr int kMaxTextureSide = 16384;

TextureWrap wrapOf(aiTextureMapMode m) {
    switch (m) {
    case aiTextureMapMode_Clamp:
    case aiTextureMapMode_Decal:
        return TextureWrap::Clamp;
    case aiTextureMapMode_Mirror:
        return TextureWrap::Mirror;
    default:
        return TextureWrap::Repeat;
    }
}

/// glTF's sampler wrap codes (10497 repeat, 33071 clamp, 33648 mirror).
TextureWrap gltfWrap(const json& sampler, const char* key) {
    if (!sampler.is_object() || !sampler.contains(key) || !sampler[key].is_number_integer())
        return TextureWrap::Repeat;
    const int v = sampler[key].get<int>();
    return v == 33071 ? TextureWrap::Clamp : v == 33648 ? TextureWrap::Mirror : TextureWrap::Repeat;
}

/// texCoord and the sampler's wrap modes of a glTF textureInfo, read from the file's JSON (assimp
/// does not pass every one of them on).
void gltfSlot(const Import& im, const json& info, TextureSlot& slot) {
    if (!info.is_object()) return;
    if (info.contains("texCoord") && info["texCoord"].is_number_unsigned())
        slot.texcoord = info["texCoord"].get<uint32_t>();
    const json& gj = im.gltfJson;
    if (!info.contains("index") || !info["index"].is_number_unsigned() || !gj.contains("textures")) return;
    const json& textures = gj["textures"];
    const size_t t = info["index"].get<size_t>();
    if (!textures.is_array() || t >= textures.size() || !textures[t].is_object()) return;
    const json& tex = textures[t];
    if (!tex.contains("sampler") || !tex["sampler"].is_number_unsigned() || !gj.contains("samplers")) return;
    const size_t si = tex["sampler"].get<size_t>();
    const json& samplers = gj["samplers"];
    if (!samplers.is_array() || si >= samplers.size()) return;
    slot.wrapS = gltfWrap(samplers[si], "wrapS");
    slot.wrapT = gltfWrap(samplers[si], "wrapT");
}

/// Checks one texture before the renderer sees it: its header against the size bound (before any
/// pixel is decoded) and, for float images, every sample for NaN and Inf. A texture it cannot
/// open is a problem (a warning; an error under --strict-textures); one that is too large or
/// holds NaN is an input error.
bool checkTexture(Import& im, Texture& t) {
    ImageHeader h;
    try {
        h = readImageHeader(t.name, t.bytes.empty() ? nullptr : &t.bytes);
    } catch (const std::exception& e) {
        im.unusable.insert(t.name + ": cannot be read (" + e.what() + ")");
        return false;
    }
    if (h.width < 1 || h.height < 1 || h.channels < 1 || h.width > kMaxTextureSide ||
        h.height > kMaxTextureSide)
        im.fail("texture " + t.name + " is " + std::to_string(h.width) + "x" + std::to_string(h.height) +
                " with " + std::to_string(h.channels) + " channels; expected 1 to " +
                std::to_string(kMaxTextureSide) + " pixels on each side");
    // Float images hold linear values whatever the slot; so do files that say they are linear.
    if (h.floatData || h.colorSpace == "Linear" || h.colorSpace == "linear") t.srgb = false;
    if (h.floatData) {
        const std::vector<float> v = readImageSamples(t.name, t.bytes.empty() ? nullptr : &t.bytes);
        size_t bad = 0;
        for (float x : v)
            bad += !std::isfinite(x);
        if (bad)
            im.fail("texture " + t.name + ": " + std::to_string(bad) +
                    " sample(s) are NaN or Inf; expected finite values");
    }
    return true;
}

/// The texture of one material channel: the file beside the mesh or the image embedded in it
/// ("*N" in assimp), checked and added to Scene::textures once per name and colour space.
void readSlot(Import& im, const aiMaterial* am, aiTextureType type, bool srgb, TextureSlot& slot) {
    if (am->GetTextureCount(type) == 0) return;
    aiString path;
    aiTextureMapping mapping = aiTextureMapping_UV;
    unsigned uvIndex = 0;
    aiTextureMapMode modes[2] = {aiTextureMapMode_Wrap, aiTextureMapMode_Wrap};
    if (am->GetTexture(type, 0, &path, &mapping, &uvIndex, nullptr, nullptr, modes) != AI_SUCCESS ||
        path.length == 0)
        return;
    Texture t;
    t.srgb = srgb;
    const std::string p = path.C_Str();
    if (const aiTexture* et = im.ai->GetEmbeddedTexture(p.c_str())) {
        if (et->mHeight != 0) {
            im.unusable.insert(im.stem + " " + p + ": uncompressed embedded texels are not supported");
            return;
        }
        const std::string hint = et->achFormatHint[0] ? et->achFormatHint : "png";
        t.name = im.in.file.string() + "#" + (p[0] == '*' ? "image" + p.substr(1) : p) + "." + hint;
        const auto* data = reinterpret_cast<const unsigned char*>(et->pcData);
        t.bytes.assign(data, data + et->mWidth);
    } else if (p.rfind("data:", 0) == 0) {
        im.unusable.insert(im.stem + " (a data: URI): not decoded by the importer");
        return;
    } else {
        const fs::path file = fs::path(p).is_absolute() ? fs::path(p) : im.in.file.parent_path() / p;
        std::error_code ec;
        if (!fs::is_regular_file(file, ec)) {
            im.unusable.insert(file.lexically_normal().string() + ": missing");
            return;
        }
        t.name = file.lexically_normal().string();
    }
    const std::string key = t.name + (srgb ? " srgb" : " linear");
    auto it = im.textureIds.find(key);
    if (it == im.textureIds.end()) {
        if (!checkTexture(im, t)) return;
        im.scene.textures.push_back(std::move(t));
        it = im.textureIds.emplace(key, int32_t(im.scene.textures.size() - 1)).first;
    }
    slot.texture = it->second;
    slot.texcoord = uvIndex;
    slot.wrapS = wrapOf(modes[0]);
    slot.wrapT = wrapOf(modes[1]);
}

/// Base colour, emissive and opacity textures of material i, and its alpha mode.
void readTextures(Import& im, const aiMaterial* am, size_t i, size_t gltfMaterials, float baseAlpha,
                  Material& pm) {
    // Colour textures are sRGB-encoded (glTF says so; 8-bit OBJ/FBX maps are by convention);
    // float images (EXR, HDR) are linear whatever the slot.
    readSlot(im, am, aiTextureType_BASE_COLOR, true, pm.baseColor);
    if (!pm.baseColor.used()) readSlot(im, am, aiTextureType_DIFFUSE, true, pm.baseColor);
    readSlot(im, am, aiTextureType_EMISSIVE, true, pm.emissive);
    readSlot(im, am, aiTextureType_OPACITY, false, pm.opacity);
    if (im.gltf && i < gltfMaterials) {
        const json& gm = im.gltfJson["materials"][i];
        if (gm.contains("pbrMetallicRoughness") && gm["pbrMetallicRoughness"].is_object() &&
            gm["pbrMetallicRoughness"].contains("baseColorTexture"))
            gltfSlot(im, gm["pbrMetallicRoughness"]["baseColorTexture"], pm.baseColor);
        if (gm.contains("emissiveTexture")) gltfSlot(im, gm["emissiveTexture"], pm.emissive);
        const std::string mode = gm.contains("alphaMode") && gm["alphaMode"].is_string()
                                     ? gm["alphaMode"].get<std::string>()
                                     : "OPAQUE";
        pm.alpha = std::isfinite(baseAlpha) ? std::clamp(baseAlpha, 0.0f, 1.0f) : 1.0f;
        if (mode == "MASK") {
            pm.alphaMode = AlphaMode::Mask;
            if (gm.contains("alphaCutoff") && gm["alphaCutoff"].is_number())
                pm.alphaCutoff = std::clamp(gm["alphaCutoff"].get<float>(), 0.0f, 1.0f);
        } else if (mode == "BLEND") {
            pm.alphaMode = AlphaMode::Mask;
            pm.alphaCutoff = 0.5f;
            im.warn(im.stem + ": material \"" + pm.name + "\" has alphaMode BLEND, rendered as MASK at 0.5");
        }
        return;
    }
    // OBJ d / map_d (and FBX opacity): a cut-out at 0.5.
    float opacity = 1.0f;
    if (am->Get(AI_MATKEY_OPACITY, opacity) == AI_SUCCESS && std::isfinite(opacity))
        pm.alpha = std::clamp(opacity, 0.0f, 1.0f);
    if (pm.opacity.used() || pm.alpha < 1.0f) pm.alphaMode = AlphaMode::Mask;
}

/// Adds the file's materials to the scene; returns the scene index of each assimp material.
/// glTF puts assimp's default material after its own ones; OBJ names it.
std::vector<uint32_t> importMaterials(Import& im, const aiScene* ai) {
    const json& gj = im.gltfJson;
    size_t gltfMaterials =
        gj.is_object() && gj.contains("materials") && gj["materials"].is_array() ? gj["materials"].size() : 0;
    std::vector<uint32_t> matIds(ai->mNumMaterials, im.in.fallbackMaterial);
    for (unsigned i = 0; i < ai->mNumMaterials; ++i) {
        const aiMaterial* am = ai->mMaterials[i];
        aiString aname;
        am->Get(AI_MATKEY_NAME, aname);
        std::string mname = aname.C_Str();
        bool isDefault = mname == AI_DEFAULT_MATERIAL_NAME || (im.gltf && i == gltfMaterials);
        if (isDefault) continue;
        Material pm;
        pm.name = im.stem + "/" + (mname.empty() ? "material" + std::to_string(i) : mname);
        aiColor4D base(0.5f, 0.5f, 0.5f, 1.0f);
        aiColor3D kd(0.5f, 0.5f, 0.5f), ke(0.0f, 0.0f, 0.0f);
        const bool hasBase = am->Get(AI_MATKEY_BASE_COLOR, base) == AI_SUCCESS;
        if (hasBase)
            kd = aiColor3D(base.r, base.g, base.b);
        else
            am->Get(AI_MATKEY_COLOR_DIFFUSE, kd);
        am->Get(AI_MATKEY_COLOR_EMISSIVE, ke);
        float strength = 1.0f;
        am->Get(AI_MATKEY_EMISSIVE_INTENSITY, strength);
        if (im.gltf && i < gltfMaterials) strength = gltfEmissiveStrength(im, i, strength);
        for (int k = 0; k < 3; ++k) {
            float v = std::isfinite(kd[k]) ? kd[k] : 0.5f;
            pm.albedo[k] = std::clamp(v, 0.0f, kMaxFileAlbedo);
            float e = ke[k] * strength;
            pm.emission[k] = std::isfinite(e) ? std::max(e, 0.0f) : 0.0f;
        }
        readTextures(im, am, i, gltfMaterials, hasBase ? base.a : 1.0f, pm);
        // A texture multiplies its factor. glTF's emissiveFactor defaults to 0 (the texture alone
        // emits nothing, as the specification says); an MTL map_Ke without Ke emits the texture.
        if (!im.gltf && pm.emissive.used() && pm.emission == glm::vec3(0.0f))
            pm.emission = glm::vec3(strength);
        im.scene.materials.push_back(pm);
        matIds[i] = uint32_t(im.scene.materials.size() - 1);
    }
    if (!im.unusable.empty()) {
        std::string list;
        for (const std::string& u : im.unusable) {
            list += (list.empty() ? "" : "; ") + u;
            im.scene.textureProblems.push_back(u);
        }
        im.warn(im.stem + ": " + std::to_string(im.unusable.size()) + " texture file" +
                (im.unusable.size() == 1 ? " is" : "s are") + " not used (" + list +
                "); their materials use their factor colours (Kd / base colour)");
    }
    return matIds;
}

/// Walks the node tree, applying node transforms, then the scene file's transform, and appends
/// every triangle of positive area.
struct Walk {
    const aiScene* ai;
    TriangleMesh& out;
    const std::vector<uint32_t>& matIds;
    bool flipWinding;

    void appendMesh(const aiMesh* mesh, const glm::mat4& g, const glm::mat3& nm, bool flip) {
        uint32_t base = uint32_t(out.positions.size());
        for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
            const aiVector3D& p = mesh->mVertices[v];
            out.positions.push_back(glm::vec3(g * glm::vec4(p.x, p.y, p.z, 1.0f)));
            glm::vec3 n(0.0f);
            if (mesh->mNormals)
                n = nm * glm::vec3(mesh->mNormals[v].x, mesh->mNormals[v].y, mesh->mNormals[v].z);
            float len = glm::length(n);
            out.normals.push_back(std::isfinite(len) && len > 1e-20f ? n / len : glm::vec3(0.0f));
        }
        // Texture coordinate sets: a set this mesh lacks is zero for its vertices.
        for (unsigned k = 0; k < kMaxTexcoordSets; ++k) {
            if (!mesh->mTextureCoords[k]) continue;
            if (out.texcoords.size() <= k) out.texcoords.resize(k + 1);
            out.texcoords[k].resize(base, glm::vec2(0.0f));
            for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
                const aiVector3D& t = mesh->mTextureCoords[k][v];
                out.texcoords[k].push_back(std::isfinite(t.x) && std::isfinite(t.y) ? glm::vec2(t.x, t.y)
                                                                                    : glm::vec2(0.0f));
            }
        }
        uint32_t mat = mesh->mMaterialIndex < matIds.size() ? matIds[mesh->mMaterialIndex] : matIds.back();
        for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
            const aiFace& face = mesh->mFaces[f];
            if (face.mNumIndices != 3) continue;
            glm::uvec3 tri(base + face.mIndices[0], base + face.mIndices[1], base + face.mIndices[2]);
            glm::vec3 e1 = out.positions[tri.y] - out.positions[tri.x],
                      e2 = out.positions[tri.z] - out.positions[tri.x];
            if (!(glm::length(glm::cross(e1, e2)) > 1e-7f * glm::dot(e1, e1) + 1e-7f * glm::dot(e2, e2)))
                continue;
            if (flip) std::swap(tri.y, tri.z);
            out.triangles.push_back(tri);
            out.materialIds.push_back(mat);
        }
    }

    void operator()(const aiNode* node, const glm::mat4& parent) {
        glm::mat4 g = parent * toGlm(node->mTransformation);
        glm::mat3 nm = glm::transpose(glm::inverse(glm::mat3(g)));
        bool flip = (glm::determinant(glm::mat3(g)) < 0.0f) != flipWinding;
        if (flipWinding) nm = -nm;
        for (unsigned mi = 0; mi < node->mNumMeshes; ++mi) {
            const aiMesh* mesh = ai->mMeshes[node->mMeshes[mi]];
            if (mesh->mPrimitiveTypes & aiPrimitiveType_TRIANGLE) appendMesh(mesh, g, nm, flip);
        }
        for (unsigned ci = 0; ci < node->mNumChildren; ++ci)
            (*this)(node->mChildren[ci], g);
    }
};

/// Any vertex still without a normal gets the area-weighted normal of its faces.
void fillMissingNormals(TriangleMesh& out) {
    bool needed = false;
    for (auto& n : out.normals)
        needed = needed || n == glm::vec3(0.0f);
    if (!needed) return;
    std::vector<glm::vec3> acc(out.positions.size(), glm::vec3(0.0f));
    for (auto& tri : out.triangles) {
        glm::vec3 fn = glm::cross(out.positions[tri.y] - out.positions[tri.x],
                                  out.positions[tri.z] - out.positions[tri.x]);
        for (int k = 0; k < 3; ++k)
            acc[tri[k]] += fn;
    }
    for (size_t v = 0; v < out.normals.size(); ++v)
        if (out.normals[v] == glm::vec3(0.0f) && glm::length(acc[v]) > 0.0f)
            out.normals[v] = glm::normalize(acc[v]);
}

/// The file's lights. glTF's KHR_lights_punctual are photometric (candela, lux); other formats'
/// lights are ignored with a warning.
void importLights(const Import& im, const aiScene* ai) {
    const std::string& fileField = im.in.field;
    const std::string& stem = im.stem;
    const glm::mat4& m = im.in.transform;
    for (unsigned li = 0; li < ai->mNumLights; ++li) {
        const aiLight* al = ai->mLights[li];
        if (!im.gltf) {
            im.warn(fileField + ": the light \"" + std::string(al->mName.C_Str()) + "\" in " + stem +
                    " is ignored (only glTF KHR_lights_punctual lights are read)");
            continue;
        }
        const aiNode* node = ai->mRootNode->FindNode(al->mName);
        glm::mat4 g = m;
        if (node) {
            std::vector<const aiNode*> chain;
            for (const aiNode* n = node; n; n = n->mParent)
                chain.push_back(n);
            for (auto it = chain.rbegin(); it != chain.rend(); ++it)
                g = g * toGlm((*it)->mTransformation);
        }
        glm::vec3 colour(al->mColorDiffuse.r, al->mColorDiffuse.g, al->mColorDiffuse.b);
        Light l;
        glm::vec3 pos = glm::vec3(g * glm::vec4(al->mPosition.x, al->mPosition.y, al->mPosition.z, 1.0f));
        glm::vec3 dir = glm::mat3(g) * glm::vec3(al->mDirection.x, al->mDirection.y, al->mDirection.z);
        dir = glm::length(dir) > 0.0f ? glm::normalize(dir) : glm::vec3(0.0f, -1.0f, 0.0f);
        switch (al->mType) {
        case aiLightSource_POINT:
            l.type = LightType::Point;
            l.position = pos;
            l.intensity = colour / float(kLumensPerWatt);
            break;
        case aiLightSource_SPOT: {
            l.type = LightType::Spot;
            l.position = pos;
            l.direction = dir;
            l.intensity = colour / float(kLumensPerWatt);
            float outer = std::clamp(al->mAngleOuterCone, 1e-4f, float(M_PI / 2));
            float inner = std::clamp(al->mAngleInnerCone, 0.0f, outer);
            l.angleDeg = glm::degrees(outer);
            l.blend = 1.0f - inner / outer;
            break;
        }
        case aiLightSource_DIRECTIONAL: {
            l.type = LightType::Sun;
            l.direction = dir;
            l.angleDeg = 0.53f;
            double halfAngle = glm::radians(0.5 * l.angleDeg);
            double solidAngle = 2.0 * M_PI * (1.0 - std::cos(halfAngle));
            l.radiance = colour / float(kLumensPerWatt * solidAngle);
            break;
        }
        default:
            im.warn(fileField + ": the light \"" + std::string(al->mName.C_Str()) + "\" in " + stem +
                    " has an unsupported type and is ignored");
            continue;
        }
        im.scene.lights.push_back(l);
    }
}

} // namespace

void importMesh(const MeshImport& in, Scene& scene, const MeshWarn& warn) {
    const fs::path& file = in.file;
    Import im{in, scene, warn, false, json(), "", nullptr, {}, {}};
    // Normals are generated only where the file has none; points and lines and zero-area
    // triangles are dropped (living_room.glb: 3,520 of its 5,088 repeat a vertex). No assimp
    // logger is created, so it prints nothing.
    Assimp::Importer importer;
    importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
    importer.SetPropertyFloat(AI_CONFIG_PP_GSN_MAX_SMOOTHING_ANGLE, 45.0f);
    // FlipUVs: (0,0) at the image's top-left corner for every format (glTF's convention and
    // OpenImageIO's, t = 0 the top row); OBJ's and FBX's bottom-left origin is flipped to it.
    const unsigned flags = aiProcess_Triangulate | aiProcess_GenSmoothNormals |
                           aiProcess_JoinIdenticalVertices | aiProcess_SortByPType |
                           aiProcess_ValidateDataStructure | aiProcess_FlipUVs;
    const aiScene* ai = importer.ReadFile(file.string(), flags);
    if (!ai || !ai->mRootNode || (ai->mFlags & AI_SCENE_FLAGS_INCOMPLETE))
        im.fail("cannot read mesh file " + file.string() + ": " + importer.GetErrorString());

    const std::string ext = lowerExtension(file);
    im.gltf = ext == ".gltf" || ext == ".glb";
    im.gltfJson = im.gltf ? readGltfJson(file) : json();
    im.stem = file.filename().string();
    im.ai = ai;

    std::vector<uint32_t> matIds = importMaterials(im, ai);
    TriangleMesh out;
    out.source = in.field + " (" + file.filename().string() + ")";
    if (matIds.empty()) matIds.push_back(in.fallbackMaterial);
    Walk{ai, out, matIds, in.flipWinding}(ai->mRootNode, in.transform);
    for (auto& set : out.texcoords)
        set.resize(out.positions.size(), glm::vec2(0.0f));
    fillMissingNormals(out);
    if (out.triangles.empty()) warn(in.field + ": " + file.filename().string() + " has no triangles");
    scene.meshes.push_back(std::move(out));
    importLights(im, ai);
}

} // namespace pp
