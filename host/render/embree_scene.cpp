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

} // namespace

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
    device_ = rtcNewDevice(nullptr);
    if (!device_)
        throw std::runtime_error("cannot create an Embree device (error " +
                                 std::to_string(int(rtcGetDeviceError(nullptr))) + ")");
    rtcSetDeviceErrorFunction(device_, &EmbreeScene::errorCallback, this);
    scene_ = rtcNewScene(device_);
    rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_HIGH);

    // Step 1: flatten all meshes into one triangle list with per-triangle normal and material.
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
                    {uint32_t(tris_.size() - 1), a, p1 - a, p2 - a, n, 0.5f * len, mm.emission});
            }
        }
    }
    if (positions_.empty()) {
        boundsMin_ = boundsMax_ = glm::vec3(0.0f);
    }

    // Step 2: the surface geometry.
    if (!triangles_.empty()) {
        RTCGeometry g = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
        auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                              3 * sizeof(float), positions_.size()));
        auto* ix = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
            g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), triangles_.size()));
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
        rtcSetGeometryMask(g, MaskSurfaces);
        rtcSetGeometryBuildQuality(g, RTC_BUILD_QUALITY_HIGH);
        rtcCommitGeometry(g);
        surfaceGeom_ = rtcAttachGeometry(scene_, g);
        rtcReleaseGeometry(g);
    }

    // Step 3: quad lights, one Embree quad each, in Scene::lights order.
    for (size_t k = 0; k < scene.lights.size(); ++k)
        if (scene.lights[k].type == LightType::Quad) quadLights_.push_back(uint32_t(k));
    if (!quadLights_.empty()) {
        RTCGeometry g = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_QUAD);
        auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                              3 * sizeof(float), 4 * quadLights_.size()));
        auto* ix = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
            g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT4, 4 * sizeof(unsigned), quadLights_.size()));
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
        rtcSetGeometryMask(g, MaskQuadLights);
        rtcCommitGeometry(g);
        quadGeom_ = rtcAttachGeometry(scene_, g);
        rtcReleaseGeometry(g);
    }
    rtcCommitScene(scene_);
    check("building the Embree scene");

    // Offsets scale with the coordinates' magnitude so that float rounding never self-intersects.
    const float extent = glm::max(glm::max(glm::abs(boundsMin_.x), glm::abs(boundsMax_.x)),
                                  glm::max(glm::max(glm::abs(boundsMin_.y), glm::abs(boundsMax_.y)),
                                           glm::max(glm::abs(boundsMin_.z), glm::abs(boundsMax_.z))));
    epsilon_ = 2e-5f * (1.0f + extent);
}

EmbreeScene::~EmbreeScene() {
    if (scene_) rtcReleaseScene(scene_);
    if (device_) rtcReleaseDevice(device_);
}

Hit EmbreeScene::intersect(const glm::vec3& o, const glm::vec3& d, float tnear, float tfar,
                           uint32_t mask) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRayHit rh;
    fillRayHit(rh, o, d, tnear, tfar, mask);
    rtcIntersect1(scene_, &ctx, &rh);
    Hit h;
    if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
        h.t = rh.ray.tfar;
        h.prim = rh.hit.primID;
        h.quadLight = rh.hit.geomID == quadGeom_;
    }
    return h;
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
    rtcOccluded1(scene_, &ctx, &r);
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
    rtcIntersect16(in.valid, scene_, &ctx, &rh);
    for (int k = 0; k < 16; ++k) {
        out[k] = Hit{};
        if (in.valid[k] && rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID) {
            out[k].t = rh.ray.tfar[k];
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
    rtcOccluded16(in.valid, scene_, &ctx, &r);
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
    rtcPointQuery(scene_, &q, &ctx, &pointQueryCallback, &st);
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
