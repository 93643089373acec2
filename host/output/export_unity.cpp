// Unity prefab (YAML 1.1 with Unity's !u! tags): one root GameObject "ReflectionProbes" and per
// probe a child GameObject with a Transform and a ReflectionProbe. Unity is left-handed with +Y up,
// so z flips: (x, y, z) here is (x, y, -z) there. A baked probe becomes a custom probe whose
// texture is our EXR, imported through a .meta beside it as a lat-long cubemap (docs/export.md).
#include "output/export.hpp"

#include "core/hash.hpp"

namespace pp {
namespace {

std::string uv3(glm::vec3 v) {
    return "{x: " + exportNumber(v.x) + ", y: " + exportNumber(v.y) + ", z: " + exportNumber(v.z) + "}";
}

glm::vec3 toUnity(glm::vec3 v) {
    return {v.x, v.y, -v.z};
}

// File ids inside the prefab: fixed for the root, three per probe, so a re-export is identical.
constexpr long long kRootObject = 1, kRootTransform = 2;
long long probeObject(size_t k) {
    return 1000 + 3 * (long long)k;
}

std::string header(int classId, long long fileId, const char* type) {
    return "--- !u!" + std::to_string(classId) + " &" + std::to_string(fileId) + "\n" + type +
           ":\n  m_ObjectHideFlags: 0\n  m_CorrespondingSourceObject: {fileID: 0}\n"
           "  m_PrefabInstance: {fileID: 0}\n  m_PrefabAsset: {fileID: 0}\n";
}

std::string gameObject(long long id, long long transform, long long probe, const std::string& name) {
    std::string o =
        header(1, id, "GameObject") +
        "  serializedVersion: 6\n  m_Component:\n  - component: {fileID: " + std::to_string(transform) +
        "}\n";
    if (probe) o += "  - component: {fileID: " + std::to_string(probe) + "}\n";
    return o + "  m_Layer: 0\n  m_Name: " + name +
           "\n  m_TagString: Untagged\n  m_Icon: {fileID: 0}\n  m_NavMeshLayer: 0\n"
           "  m_StaticEditorFlags: 0\n  m_IsActive: 1\n";
}

std::string transform(long long id, long long object, glm::vec3 position,
                      const std::vector<long long>& children, long long father, size_t order) {
    std::string o = header(4, id, "Transform") + "  m_GameObject: {fileID: " + std::to_string(object) +
                    "}\n  serializedVersion: 2\n  m_LocalRotation: {x: 0, y: 0, z: 0, w: 1}\n"
                    "  m_LocalPosition: " +
                    uv3(position) +
                    "\n  m_LocalScale: {x: 1, y: 1, z: 1}\n  m_ConstrainProportionsScale: 0\n";
    o += children.empty() ? "  m_Children: []\n" : "  m_Children:\n";
    for (long long c : children)
        o += "  - {fileID: " + std::to_string(c) + "}\n";
    return o + "  m_Father: {fileID: " + std::to_string(father) +
           "}\n  m_RootOrder: " + std::to_string(order) + "\n  m_LocalEulerAnglesHint: {x: 0, y: 0, z: 0}\n";
}

} // namespace

std::string unityGuid(const ProbesFile& f, const ProbeRecord& p) {
    const std::string key = "probeplace:" + f.sceneName + ":" + p.baked;
    return hex16(fnv1a(key)) + hex16(fnv1a(key, fnv1a("unity")));
}

std::string unityTextureMeta(const std::string& guid) {
    // textureShape 2 is a cube; generateCubemap 2 reads the 2:1 image as latitude-longitude.
    // Linear (sRGBTexture 0): the EXR holds linear radiance.
    return "fileFormatVersion: 2\nguid: " + guid +
           "\nTextureImporter:\n  serializedVersion: 12\n  mipmaps:\n    mipMapMode: 0\n    enableMipMap: 1\n"
           "  textureType: 0\n  textureShape: 2\n  generateCubemap: 2\n  sRGBTexture: 0\n"
           "  isReadable: 0\n  userData: probeplace\n  assetBundleName: \n  assetBundleVariant: \n";
}

std::string unityPrefab(const ProbesFile& f, const Scene* scene) {
    std::string o = "%YAML 1.1\n%TAG !u! tag:unity3d.com,2011:\n";
    std::vector<long long> children;
    for (size_t k = 0; k < f.probes.size(); ++k)
        children.push_back(probeObject(k) + 1);
    o += gameObject(kRootObject, kRootTransform, 0, "ReflectionProbes");
    o += transform(kRootTransform, kRootObject, glm::vec3(0.0f), children, 0, 0);
    const std::filesystem::path folder = f.folder();
    for (size_t k = 0; k < f.probes.size(); ++k) {
        const ProbeRecord& p = f.probes[k];
        const EngineBox e = engineBox(p, f.spacing, scene);
        const long long go = probeObject(k), tr = go + 1, rp = go + 2;
        char name[32];
        std::snprintf(name, sizeof name, "Probe_%03d", p.id);
        o += gameObject(go, tr, rp, name);
        o += transform(tr, go, toUnity(p.position), {}, kRootTransform, k);
        const bool baked = !p.baked.empty() && std::filesystem::exists(folder / p.baked);
        // m_Mode: 0 baked (Unity bakes it), 2 custom (our EXR).
        o += header(215, rp, "ReflectionProbe") + "  m_GameObject: {fileID: " + std::to_string(go) +
             "}\n  m_Enabled: 1\n  serializedVersion: 2\n  m_Type: 0\n  m_Mode: " + (baked ? "2" : "0") +
             "\n  m_RefreshMode: 0\n  m_TimeSlicingMode: 0\n  m_Resolution: 128\n  m_UpdateFrequency: 0\n";
        // The box size has no handedness; the offset from the probe flips z like every position.
        o += "  m_BoxSize: " + uv3(e.size) + "\n  m_BoxOffset: " + uv3(toUnity(e.centre - p.position)) + "\n";
        o += "  m_NearClip: " + exportNumber(std::min(0.05f, 0.1f * f.spacing)) +
             "\n  m_FarClip: " + exportNumber(std::max(e.farDistance, 1.0f)) +
             "\n  m_ShadowDistance: 100\n  m_ClearFlags: 1\n"
             "  m_BackGroundColor: {r: 0, g: 0, b: 0, a: 0}\n  m_CullingMask:\n    serializedVersion: 2\n"
             "    m_Bits: 4294967295\n  m_IntensityMultiplier: 1\n  m_BlendDistance: " +
             exportNumber(e.blendDistance) +
             "\n  m_HDR: 1\n  m_BoxProjection: 1\n  m_RenderDynamicObjects: 0\n  m_UseOcclusionCulling: 1\n"
             "  m_Importance: 1\n";
        o += baked ? "  m_CustomBakedTexture: {fileID: 8900000, guid: " + unityGuid(f, p) + ", type: 3}\n"
                   : "  m_CustomBakedTexture: {fileID: 0}\n";
        o += "  m_BakedTexture: {fileID: 0}\n";
    }
    return o;
}

} // namespace pp
