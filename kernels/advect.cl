/* advect.cl — RK2 tracing of one particle per valid grid point (docs/design.md, "Tracing").
 * field_prepare
 *   In:  light (fx, fy, fz, Σ Y ΔΩ) per grid point, state (0 = valid) per grid point.
 *   Out: field (gx, gy, gz, 1) per valid point, g = f/|f| with |f| scaled before it is
 *        squared (magnitudes 1e-30…1e30 stay finite); (0,0,0,1) where the light is
 *        isotropic or black (|f| <= eps Σ Y ΔΩ); (0,0,0,0) at invalid points.
 *   NDRange: one work-item per grid point.
 * advect
 *   In:  field, the grid, start grid index per particle.
 *   Out: end cell, steps, reason. The end cell is the valid point nearest the last
 *        position; for a trapped particle, nearest the centre of its closed loop (the
 *        mean of the trap window), so that a particle circling a sink within a step of
 *        it ends at the sink and not at whichever neighbour it stood closest to last.
 *   NDRange: one work-item per particle.
 * Twin: fieldTwin() and advectTwin() in host/trace/advect.cpp. */
#include "probeplace/shared_types.h"

__kernel void field_prepare(__global const float4* light, __global const uchar* state,
                            const pp_uint n, const float eps, __global float4* field) {
    const uint k = get_global_id(0);
    if (k >= n) return;
    if (state[k] != 0) {
        field[k] = (float4)(0.0f);
        return;
    }
    const float4 f = light[k];
    const float s = fmax(fabs(f.x), fmax(fabs(f.y), fabs(f.z)));
    if (!(s > 0.0f)) {
        field[k] = (float4)(0.0f, 0.0f, 0.0f, 1.0f);
        return;
    }
    const float3 u = f.xyz / s; /* largest component ±1: the square cannot overflow */
    const float len = sqrt(dot(u, u));
    /* |f| <= eps·flux, compared without forming |f| (s·len could overflow only past 3e38). */
    if (s * len <= eps * f.w) {
        field[k] = (float4)(0.0f, 0.0f, 0.0f, 1.0f);
        return;
    }
    field[k] = (float4)(u / len, 1.0f);
}

typedef struct {
    float3 v;
    float weight; /* Σ of the trilinear weights of the valid corners; 0: none */
} Sample;

static int gridIndex(const PpGridParams g, int x, int y, int z) {
    return (z * g.ny + y) * g.nx + x;
}

static bool inside(const PpGridParams g, float3 p) {
    return p.x >= 0.0f && p.y >= 0.0f && p.z >= 0.0f && p.x <= (float)(g.nx - 1) &&
           p.y <= (float)(g.ny - 1) && p.z <= (float)(g.nz - 1);
}

/* The grid point nearest p (p inside the grid). */
static int nearest(const PpGridParams g, float3 p) {
    const int x = clamp((int)floor(p.x + 0.5f), 0, g.nx - 1);
    const int y = clamp((int)floor(p.y + 0.5f), 0, g.ny - 1);
    const int z = clamp((int)floor(p.z + 0.5f), 0, g.nz - 1);
    return gridIndex(g, x, y, z);
}

/* A position the particle may occupy: inside the grid, nearest point valid. */
static bool admissible(const PpGridParams g, __global const float4* field, float3 p) {
    return inside(g, p) && field[nearest(g, p)].w > 0.0f;
}

/* Trilinear over the valid corners only (weights renormalised by the caller). */
static Sample interpolate(const PpGridParams g, __global const float4* field, float3 p) {
    Sample s;
    s.v = (float3)(0.0f);
    s.weight = 0.0f;
    if (!inside(g, p)) return s;
    const int x0 = min((int)floor(p.x), max(g.nx - 2, 0));
    const int y0 = min((int)floor(p.y), max(g.ny - 2, 0));
    const int z0 = min((int)floor(p.z), max(g.nz - 2, 0));
    const float3 t = p - (float3)((float)x0, (float)y0, (float)z0);
    for (int c = 0; c < 8; ++c) {
        const int dx = c & 1, dy = (c >> 1) & 1, dz = c >> 2;
        const int x = x0 + dx, y = y0 + dy, z = z0 + dz;
        if (x >= g.nx || y >= g.ny || z >= g.nz) continue;
        const float w = (dx ? t.x : 1.0f - t.x) * (dy ? t.y : 1.0f - t.y) * (dz ? t.z : 1.0f - t.z);
        const float4 f = field[gridIndex(g, x, y, z)];
        if (f.w > 0.0f && w > 0.0f) {
            s.v += w * f.xyz;
            s.weight += w;
        }
    }
    return s;
}

__kernel void advect(__global const float4* field, const PpGridParams g, const PpAdvectParams a,
                     __global const uint* start, __global uint* endCell, __global uint* stepsOut,
                     __global uchar* reasonOut) {
    const uint k = get_global_id(0);
    if (k >= a.particleCount) return;
    const int s0 = start[k];
    const int nxy = g.nx * g.ny;
    float3 p = (float3)((float)(s0 % g.nx), (float)((s0 / g.nx) % g.ny), (float)(s0 / nxy));
    float3 ring[PP_TRAP_WINDOW];
    ring[0] = p;
    int steps = 0;
    uchar reason = PP_UNTERMINATED;
    while (steps < a.maxSteps) {
        const Sample k1 = interpolate(g, field, p);
        const float l1 = length(k1.v);
        if (!(l1 > a.stagnationEpsilon * k1.weight)) {
            reason = PP_STAGNATED;
            break;
        }
        const float3 mid = p + (0.5f * a.step / l1) * k1.v;
        const Sample k2 = interpolate(g, field, mid);
        const float l2 = length(k2.v);
        if (k2.weight == 0.0f) {
            reason = PP_BLOCKED;
            break;
        }
        if (!(l2 > a.stagnationEpsilon * k2.weight)) {
            reason = PP_STAGNATED;
            break;
        }
        const float3 next = p + (a.step / l2) * k2.v;
        if (!admissible(g, field, next)) {
            reason = PP_BLOCKED;
            break;
        }
        p = next;
        ++steps;
        const int slot = steps % PP_TRAP_WINDOW;
        if (steps >= PP_TRAP_WINDOW && distance(p, ring[slot]) < a.trapDistance) {
            reason = PP_TRAPPED;
            break;
        }
        ring[slot] = p;
    }
    int end = nearest(g, p);
    if (reason == PP_TRAPPED) {
        float3 centre = (float3)(0.0f);
        for (int i = 0; i < PP_TRAP_WINDOW; ++i) centre += ring[i];
        centre *= 1.0f / PP_TRAP_WINDOW;
        if (admissible(g, field, centre)) end = nearest(g, centre);
    }
    endCell[k] = end;
    stepsOut[k] = steps;
    reasonOut[k] = reason;
}
