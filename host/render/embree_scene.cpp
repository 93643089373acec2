// Embree device and scene; see embree_scene.hpp.
#include "render/embree_scene.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pp {

namespace {

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection §5.1.5).
glm::vec3 closestPointOnTriangle(const glm::vec3& p, const glm::vec3& a, const glm::vec3& b,
                                 const glm::vec3& c) {
    const glm::vec3 ab = b - a, ac = c - a, ap = p - a;
    const float d1 = glm::dot(ab, ap), d2 = glm::dot(ac, ap);
    if (d1 <= 0 && d2 <= 0) return a;
    const glm::vec3 bp = p - b;
    const float d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
    if (d3 >= 0 && d4 <= d3) return b;
    const float vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
    const glm::vec3 cp = p - c;
    const float d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
    if (d6 >= 0 && d5 <= d6) return c;
    const float vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
    const float va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    const float denom = 1.0f / (va + vb + vc);
    return a + ab * (vb * denom) + ac * (vc * denom);
}

struct PointQueryState {
    const EmbreeScene* scene;
    const glm::vec3* positions;
    const glm::uvec3* triangles;
    unsigned surfaceGeom;
    float best;
    bool stopAtFirst;
};

bool pointQueryCallback(RTCPointQueryFunctionArguments* args) {
    auto* st = static_cast<PointQueryState*>(args->userPtr);
    if (args->geomID != st->surfaceGeom) return false;
    const glm::uvec3 tri = st->triangles[args->primID];
    const glm::vec3 p(args->query->x, args->query->y, args->query->z);
    const glm::vec3 q =
        closestPointOnTriangle(p, st->positions[tri.x], st->positions[tri.y], st->positions[tri.z]);
    const float d = glm::length(q - p);
    if (d < st->best) {
        st->best = d;
        args->query->radius = st->stopAtFirst ? 0.0f : d;
        return true;
    }
    return false;
}

void fillRayHit(RTCRayHit& rh, const glm::vec3& o, const glm::vec3& d, float tnear, float tfar,
                uint32_t mask) {
    rh.ray.org_x = o.x;
    rh.ray.org_y = o.y;
    rh.ray.org_z = o.z;
    rh.ray.dir_x = d.x;
    rh.ray.dir_y = d.y;
    rh.ray.dir_z = d.z;
    rh.ray.tnear = tnear;
    rh.ray.tfar = tfar;
    rh.ray.time = 0.0f;
    rh.ray.mask = mask;
    rh.ray.id = 0;
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
}

/// gamma(n) of pbrt: a bound on the relative error of n float operations.
constexpr float gamma(int n) {
    constexpr float eps = 0.5f * std::numeric_limits<float>::epsilon();
    return (float(n) * eps) / (1.0f - float(n) * eps);
}

} // namespace

glm::vec3 offsetRayOrigin(const SurfacePoint& sp, const glm::vec3& n, const glm::vec3& w) {
    const float d = glm::dot(glm::abs(n), sp.error);
    glm::vec3 offset = d * n;
    if (glm::dot(w, n) < 0.0f) offset = -offset;
    glm::vec3 po = sp.p + offset;
    // Round away from the surface so that the offset point is never on its other side.
    for (int i = 0; i < 3; ++i) {
        if (offset[i] > 0.0f)
            po[i] = std::nextafter(po[i], std::numeric_limits<float>::infinity());
        else if (offset[i] < 0.0f)
            po[i] = std::nextafter(po[i], -std::numeric_limits<float>::infinity());
    }
    return po;
}

SurfacePoint EmbreeScene::surfacePoint(const Hit& h) const {
    const glm::uvec3 t = triangles_[h.prim];
    const float b1 = h.u, b2 = h.v, b0 = 1.0f - b1 - b2;
    const glm::vec3 p0 = b0 * positions_[t.x], p1 = b1 * positions_[t.y], p2 = b2 * positions_[t.z];
    // pbrt-v4's bound for a point interpolated from barycentrics (Pharr et al., §6.8.5).
    return {p0 + p1 + p2, gamma(7) * (glm::abs(p0) + glm::abs(p1) + glm::abs(p2))};
}

void EmbreeScene::errorCallback(void* user, RTCError code, const char* message) {
    // Embree calls this from inside its C API, where an exception must not pass; keep the first
    // message and let check() throw it once the call has returned.
    auto* self = static_cast<EmbreeScene*>(user);
    std::lock_guard<std::mutex> lock(self->errorMutex_);
    if (self->error_.empty())
        self->error_ = "Embree error " + std::to_string(int(code)) + ": " + (message ? message : "");
}

void EmbreeScene::check(const char* what) const {
    std::lock_guard<std::mutex> lock(errorMutex_);
    if (!error_.empty()) throw std::runtime_error(std::string(what) + ": " + error_);
}

EmbreeScene::EmbreeScene(const Scene& scene) {
    device_.reset(rtcNewDevice(nullptr));
    if (!device_)
        throw std::runtime_error("cannot create an Embree device (error " +
                                 std::to_string(int(rtcGetDeviceError(nullptr))) + ")");
    rtcSetDeviceErrorFunction(device_.get(), &EmbreeScene::errorCallback, this);
    scene_.reset(rtcNewScene(device_.get()));
    check("creating the Embree scene");
    rtcSetSceneBuildQuality(scene_.get(), RTC_BUILD_QUALITY_HIGH);
    loadTextures(scene);
    flatten(scene);
    measureTexcoords();
    attachSurfaces();
    attachQuadLights(scene);
    rtcCommitScene(scene_.get());
    check("building the Embree scene");

    // Offsets scale with the coordinates' magnitude so that float rounding never self-intersects.
    const float extent = glm::max(glm::max(glm::abs(boundsMin_.x), glm::abs(boundsMax_.x)),
                                  glm::max(glm::max(glm::abs(boundsMin_.y), glm::abs(boundsMax_.y)),
                                           glm::max(glm::abs(boundsMin_.z), glm::abs(boundsMax_.z))));
    epsilon_ = 2e-5f * (1.0f + extent);
}

// All meshes as one triangle list with per-triangle normal and material, and the emitters.
void EmbreeScene::flatten(const Scene& scene) {
    size_t nv = 0, nt = 0;
    for (const auto& m : scene.meshes) {
        nv += m.positions.size();
        nt += m.triangles.size();
    }
    positions_.reserve(nv);
    triangles_.reserve(nt);
    tris_.reserve(nt);
    boundsMin_ = glm::vec3(std::numeric_limits<float>::max());
    boundsMax_ = glm::vec3(-std::numeric_limits<float>::max());
    for (const auto& m : scene.meshes) {
        const uint32_t base = uint32_t(positions_.size());
        for (const auto& p : m.positions) {
            positions_.push_back(p);
            boundsMin_ = glm::min(boundsMin_, p);
            boundsMax_ = glm::max(boundsMax_, p);
        }
        if (textures_) {
            // Texture coordinates, padded so that every set has one per flattened vertex.
            if (texcoords_.size() < m.texcoords.size()) texcoords_.resize(m.texcoords.size());
            for (size_t set = 0; set < texcoords_.size(); ++set) {
                texcoords_[set].resize(base, glm::vec2(0.0f));
                if (set < m.texcoords.size() && m.texcoords[set].size() == m.positions.size())
                    texcoords_[set].insert(texcoords_[set].end(), m.texcoords[set].begin(),
                                           m.texcoords[set].end());
                texcoords_[set].resize(positions_.size(), glm::vec2(0.0f));
            }
        }
        const bool hasNormals = m.normals.size() == m.positions.size();
        for (size_t k = 0; k < m.triangles.size(); ++k) {
            const glm::uvec3 t = m.triangles[k];
            if (t.x >= m.positions.size() || t.y >= m.positions.size() || t.z >= m.positions.size())
                throw std::runtime_error(m.source + ": triangle " + std::to_string(k) +
                                         " indexes past its vertices");
            const uint32_t mat = k < m.materialIds.size() ? m.materialIds[k] : 0u;
            if (mat >= scene.materials.size())
                throw std::runtime_error(m.source + ": triangle " + std::to_string(k) + " names material " +
                                         std::to_string(mat) + " of " +
                                         std::to_string(scene.materials.size()));
            const glm::vec3 a = m.positions[t.x], b = m.positions[t.y], c = m.positions[t.z];
            glm::vec3 n = glm::cross(b - a, c - a);
            const float len = glm::length(n);
            n = len > 0.0f ? n / len : glm::vec3(0, 1, 0);
            if (hasNormals && glm::dot(n, m.normals[t.x] + m.normals[t.y] + m.normals[t.z]) < 0.0f) n = -n;
            triangles_.push_back(t + glm::uvec3(base));
            tris_.push_back({n, mat});
            const Material& mm = scene.materials[mat];
            if (len > 0.0f && glm::max(mm.emission.x, glm::max(mm.emission.y, mm.emission.z)) > 0.0f) {
                const bool flipped = glm::dot(n, glm::cross(b - a, c - a)) < 0.0f;
                // Keep the winding that matches the front normal so e1 x e2 points along it.
                const glm::vec3 p1 = flipped ? c : b, p2 = flipped ? b : c;
                emissive_.push_back(
                    {uint32_t(tris_.size() - 1), a, p1 - a, p2 - a, n, 0.5f * len, mm.emission, flipped});
            }
        }
    }
    if (positions_.empty()) boundsMin_ = boundsMax_ = glm::vec3(0.0f);
}

void EmbreeScene::attachSurfaces() {
    if (triangles_.empty()) return;
    GeometryHandle g(rtcNewGeometry(device_.get(), RTC_GEOMETRY_TYPE_TRIANGLE));
    check("creating the triangle geometry");
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
        g.get(), RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), positions_.size()));
    auto* ix = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        g.get(), RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), triangles_.size()));
    check("allocating the triangle buffers");
    for (size_t k = 0; k < positions_.size(); ++k) {
        v[3 * k] = positions_[k].x;
        v[3 * k + 1] = positions_[k].y;
        v[3 * k + 2] = positions_[k].z;
    }
    for (size_t k = 0; k < triangles_.size(); ++k) {
        ix[3 * k] = triangles_[k].x;
        ix[3 * k + 1] = triangles_[k].y;
        ix[3 * k + 2] = triangles_[k].z;
    }
    rtcSetGeometryMask(g.get(), MaskSurfaces);
    if (anyCutout_) {
        // Only scenes with cut-out materials pay for a filter call per candidate hit.
        rtcSetGeometryUserData(g.get(), this);
        rtcSetGeometryIntersectFilterFunction(g.get(), &EmbreeScene::alphaFilter);
        rtcSetGeometryOccludedFilterFunction(g.get(), &EmbreeScene::alphaFilter);
    }
    rtcSetGeometryBuildQuality(g.get(), RTC_BUILD_QUALITY_HIGH);
    rtcCommitGeometry(g.get());
    surfaceGeom_ = rtcAttachGeometry(scene_.get(), g.get());
    check("attaching the triangle geometry");
}

// One Embree quad per quad light, in Scene::lights order.
void EmbreeScene::attachQuadLights(const Scene& scene) {
    for (size_t k = 0; k < scene.lights.size(); ++k)
        if (scene.lights[k].type == LightType::Quad) quadLights_.push_back(uint32_t(k));
    if (quadLights_.empty()) return;
    GeometryHandle g(rtcNewGeometry(device_.get(), RTC_GEOMETRY_TYPE_QUAD));
    check("creating the quad light geometry");
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
        g.get(), RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), 4 * quadLights_.size()));
    auto* ix = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        g.get(), RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT4, 4 * sizeof(unsigned), quadLights_.size()));
    check("allocating the quad light buffers");
    for (size_t q = 0; q < quadLights_.size(); ++q) {
        const Light& l = scene.lights[quadLights_[q]];
        const glm::vec3 corners[4] = {l.corner, l.corner + l.u, l.corner + l.u + l.v, l.corner + l.v};
        for (int c = 0; c < 4; ++c) {
            v[3 * (4 * q + c)] = corners[c].x;
            v[3 * (4 * q + c) + 1] = corners[c].y;
            v[3 * (4 * q + c) + 2] = corners[c].z;
            ix[4 * q + c] = unsigned(4 * q + c);
            boundsMin_ = glm::min(boundsMin_, corners[c]);
            boundsMax_ = glm::max(boundsMax_, corners[c]);
        }
    }
    rtcSetGeometryMask(g.get(), MaskQuadLights);
    rtcCommitGeometry(g.get());
    quadGeom_ = rtcAttachGeometry(scene_.get(), g.get());
    check("attaching the quad light geometry");
}

void EmbreeScene::loadTextures(const Scene& scene) {
    cutouts_.resize(scene.materials.size());
    for (size_t k = 0; k < scene.materials.size(); ++k) {
        const Material& m = scene.materials[k];
        Cutout& c = cutouts_[k];
        if (m.alphaMode != AlphaMode::Mask) continue;
        c.active = true;
        c.slot = m.opacity.used() ? m.opacity : m.baseColor;
        c.firstChannel = m.opacity.used();
        c.alpha = m.alpha;
        c.cutoff = m.alphaCutoff;
        anyCutout_ = true;
    }
    bool any = anyCutout_;
    for (const Material& m : scene.materials)
        any = any || m.textured();
    if (!any) return; // the image module is not even loaded
    textures_ = std::make_unique<TextureLookup>();
    for (const Texture& t : scene.textures) {
        try {
            lookupId_.push_back(textures_->add(t.name, t.bytes.empty() ? nullptr : &t.bytes));
        } catch (const std::exception& e) {
            throw std::runtime_error(t.name + ": cannot open the texture: " + e.what());
        }
        srgb_.push_back(t.srgb ? 1 : 0);
    }
}

// Texture-coordinate units per metre of each triangle, per set, for the lookups' footprints.
void EmbreeScene::measureTexcoords() {
    uvPerMetre_.resize(texcoords_.size());
    for (size_t set = 0; set < texcoords_.size(); ++set) {
        const std::vector<glm::vec2>& tc = texcoords_[set];
        uvPerMetre_[set].resize(triangles_.size());
        for (size_t k = 0; k < triangles_.size(); ++k) {
            const glm::uvec3 t = triangles_[k];
            const glm::vec2 a = tc[t.y] - tc[t.x], b = tc[t.z] - tc[t.x];
            const float uvArea = std::fabs(a.x * b.y - a.y * b.x);
            const float area =
                glm::length(glm::cross(positions_[t.y] - positions_[t.x], positions_[t.z] - positions_[t.x]));
            const float r = area > 0.0f ? std::sqrt(uvArea / area) : 0.0f;
            uvPerMetre_[set][k] = std::isfinite(r) ? r : 0.0f;
        }
    }
}

glm::vec2 EmbreeScene::texcoord(uint32_t prim, float u, float v, uint32_t set) const {
    if (set >= texcoords_.size()) return glm::vec2(0.0f);
    const glm::uvec3 t = triangles_[prim];
    const std::vector<glm::vec2>& tc = texcoords_[set];
    return (1.0f - u - v) * tc[t.x] + u * tc[t.y] + v * tc[t.z];
}

namespace {
/// The sRGB transfer function decoded through a table of 4097 entries over [0, 1], linearly
/// interpolated (error below 1e-6, far under an 8-bit step): three pow() calls per lookup
/// would cost as much as the lookup itself.
float srgbToLinear(float c) {
    static const std::vector<float> table = [] {
        std::vector<float> t(4098);
        for (size_t k = 0; k < t.size(); ++k) {
            const double x = std::min(1.0, double(k) / 4096.0);
            t[k] = float(x <= 0.04045 ? x / 12.92 : std::pow((x + 0.055) / 1.055, 2.4));
        }
        return t;
    }();
    if (!(c > 0.0f)) return 0.0f;
    if (c >= 1.0f) return c == 1.0f ? 1.0f : std::pow((c + 0.055f) * (1.0f / 1.055f), 2.4f);
    const float x = c * 4096.0f;
    const size_t k = size_t(x);
    const float f = x - float(k);
    return table[k] + f * (table[k + 1] - table[k]);
}
} // namespace

glm::vec4 EmbreeScene::sample(const TextureSlot& slot, uint32_t prim, float u, float v, float footprint,
                              bool blend) const {
    if (!slot.used() || !textures_ || size_t(slot.texture) >= lookupId_.size()) return glm::vec4(1.0f);
    const glm::vec2 uv = texcoord(prim, u, v, slot.texcoord);
    const float width = footprint > 0.0f && slot.texcoord < uvPerMetre_.size()
                            ? footprint * uvPerMetre_[slot.texcoord][prim]
                            : 0.0f;
    glm::vec4 c = textures_->sample(lookupId_[size_t(slot.texture)], uv, width, int(slot.wrapS),
                                    int(slot.wrapT), blend);
    if (srgb_[size_t(slot.texture)])
        for (int k = 0; k < 3; ++k)
            c[k] = srgbToLinear(c[k]);
    return c;
}

bool EmbreeScene::cutOut(uint32_t prim, float u, float v) const {
    const Cutout& c = cutouts_[tris_[prim].material];
    if (!c.active) return false;
    float alpha = c.alpha;
    if (c.slot.used()) {
        const glm::vec4 t = sample(c.slot, prim, u, v);
        alpha *= c.firstChannel ? t.x : t.w;
    }
    return alpha < c.cutoff;
}

void EmbreeScene::alphaFilter(const RTCFilterFunctionNArguments* args) {
    const auto* self = static_cast<const EmbreeScene*>(args->geometryUserPtr);
    for (unsigned i = 0; i < args->N; ++i) {
        if (args->valid[i] != -1) continue;
        const uint32_t prim = RTCHitN_primID(args->hit, args->N, i);
        if (self->cutOut(prim, RTCHitN_u(args->hit, args->N, i), RTCHitN_v(args->hit, args->N, i)))
            args->valid[i] = 0; // through the cut-out texel: Embree goes on to the next hit
    }
}

Hit EmbreeScene::intersect(const glm::vec3& o, const glm::vec3& d, float tnear, float tfar,
                           uint32_t mask) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRayHit rh;
    fillRayHit(rh, o, d, tnear, tfar, mask);
    rtcIntersect1(scene_.get(), &ctx, &rh);
    Hit h;
    if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
        h.t = rh.ray.tfar;
        h.u = rh.hit.u;
        h.v = rh.hit.v;
        h.prim = rh.hit.primID;
        h.quadLight = rh.hit.geomID == quadGeom_;
    }
    return h;
}

bool EmbreeScene::sees(const glm::vec3& a, const glm::vec3& b) const {
    const float len = glm::length(b - a);
    return len < 1e-6f || !occluded(a, (b - a) / len, epsilon(), len - epsilon(), MaskSurfaces);
}

bool EmbreeScene::occluded(const glm::vec3& o, const glm::vec3& d, float tnear, float tfar,
                           uint32_t mask) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRay r;
    r.org_x = o.x;
    r.org_y = o.y;
    r.org_z = o.z;
    r.dir_x = d.x;
    r.dir_y = d.y;
    r.dir_z = d.z;
    r.tnear = tnear;
    r.tfar = tfar;
    r.time = 0.0f;
    r.mask = mask;
    r.id = 0;
    r.flags = 0;
    rtcOccluded1(scene_.get(), &ctx, &r);
    return r.tfar < 0.0f;
}

void EmbreeScene::intersect16(const Ray16Input& in, Hit out[16], bool coherent, uint32_t mask) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    if (coherent) ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    RTCRayHit16 rh;
    for (int k = 0; k < 16; ++k) {
        rh.ray.org_x[k] = in.ox[k];
        rh.ray.org_y[k] = in.oy[k];
        rh.ray.org_z[k] = in.oz[k];
        rh.ray.dir_x[k] = in.dx[k];
        rh.ray.dir_y[k] = in.dy[k];
        rh.ray.dir_z[k] = in.dz[k];
        rh.ray.tnear[k] = in.tnear[k];
        rh.ray.tfar[k] = in.tfar[k];
        rh.ray.time[k] = 0.0f;
        rh.ray.mask[k] = mask;
        rh.ray.id[k] = unsigned(k);
        rh.ray.flags[k] = 0;
        rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
        rh.hit.primID[k] = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
    }
    rtcIntersect16(in.valid, scene_.get(), &ctx, &rh);
    for (int k = 0; k < 16; ++k) {
        out[k] = Hit{};
        if (in.valid[k] && rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID) {
            out[k].t = rh.ray.tfar[k];
            out[k].u = rh.hit.u[k];
            out[k].v = rh.hit.v[k];
            out[k].prim = rh.hit.primID[k];
            out[k].quadLight = rh.hit.geomID[k] == quadGeom_;
        }
    }
}

void EmbreeScene::occluded16(const Ray16Input& in, bool out[16], uint32_t mask) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRay16 r;
    for (int k = 0; k < 16; ++k) {
        r.org_x[k] = in.ox[k];
        r.org_y[k] = in.oy[k];
        r.org_z[k] = in.oz[k];
        r.dir_x[k] = in.dx[k];
        r.dir_y[k] = in.dy[k];
        r.dir_z[k] = in.dz[k];
        r.tnear[k] = in.tnear[k];
        r.tfar[k] = in.tfar[k];
        r.time[k] = 0.0f;
        r.mask[k] = mask;
        r.id[k] = unsigned(k);
        r.flags[k] = 0;
    }
    rtcOccluded16(in.valid, scene_.get(), &ctx, &r);
    for (int k = 0; k < 16; ++k)
        out[k] = in.valid[k] && r.tfar[k] < 0.0f;
}

// One point query: the closest surface distance found within radius, starting from best (and
// stopping at the first triangle closer than best when anyHit).
float EmbreeScene::pointQuery(const glm::vec3& p, float radius, float best, bool anyHit) const {
    RTCPointQuery q;
    q.x = p.x;
    q.y = p.y;
    q.z = p.z;
    q.time = 0.0f;
    q.radius = radius;
    RTCPointQueryContext ctx;
    rtcInitPointQueryContext(&ctx);
    PointQueryState st{this, positions_.data(), triangles_.data(), surfaceGeom_, best, anyHit};
    rtcPointQuery(scene_.get(), &q, &ctx, &pointQueryCallback, &st);
    return st.best;
}

float EmbreeScene::closestSurfaceDistance(const glm::vec3& p, float maxRadius) const {
    if (triangles_.empty()) return std::numeric_limits<float>::infinity();
    const float best = pointQuery(p, maxRadius, std::numeric_limits<float>::infinity(), false);
    return best <= maxRadius ? best : std::numeric_limits<float>::infinity();
}

bool EmbreeScene::surfaceWithin(const glm::vec3& p, float radius) const {
    if (triangles_.empty() || !(radius > 0.0f)) return false;
    return pointQuery(p, radius, radius, true) < radius;
}

} // namespace pp
