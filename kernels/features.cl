/* features.cl — the features of docs/design.md ("Features") for a batch of probes.
 * In:  images, planar RGB per probe (probe k at k*imageStride: R plane, G plane,
 *      B plane, rows from the top), read in place (no padding needed);
 *      colTable (per column: cos/sin(2π kx i/W) for kx = 0..K, cos φ, sin φ, mask;
 *      each a row of paddedWidth floats) and rowTable (per row: sin θ, cos θ, ΔΩ,
 *      cos/sin(2π ky j/H) for ky = 0..K), both computed in float64 on the host.
 * Out: light (fx, fy, fz, Σ Y ΔΩ), lumHist [LUM_BINS], hueHist [HUE_BINS] and
 *      fftMag [FFT_COUNT] per probe; the coefficient order is that of fftCoefficients();
 *      nonFinite: the NaN and Inf values of each probe, which the host turns into an
 *      error before any feature is used (one pass over the pixels instead of two).
 * NDRange: features(): 1-D, one work-item per probe; each walks its rows 8 pixels at
 *      a time in float8, so that a CPU device gets its SIMD lanes from the vector type.
 *      features_wg() (for GPUs, below): one work-group of WG_SIZE items per probe.
 * Twin: featuresTwin() in host/features/features.cpp. */
#include "probeplace/shared_types.h"

#define FFT_COUNT (FFT_ORDER * FFT_ORDER + FFT_ORDER + 1)
#define ROW_STRIDE (3 + 2 * (FFT_ORDER + 1))

/* log2 of positive finite floats (y >= FLT_MIN), to about 1e-7 absolute like the library's:
 * the exponent plus log2(m) for m in [sqrt(1/2), sqrt(2)) from the series
 * 2/ln 2 (t + t^3/3 + t^5/5 + t^7/7 + t^9/9), t = (m - 1)/(m + 1), |t| < 0.172, whose next
 * term is below 1e-9. The library's log2 handles every input and costs a quarter of the kernel.
 * The reduction is integer arithmetic alone (as musl's log2f): adding 1 - sqrt(1/2) in the
 * bits carries into the exponent exactly when the mantissa is at least sqrt(2)'s. It used to
 * compare the mantissa with sqrt(2) and subtract the comparison (-1 per true lane, OpenCL C
 * 6.3.d); clang folds that into a zero extension of the <8 x i1> compare, which Oclgrind 21.10
 * evaluates as 255 instead of 1, so every value with such a mantissa came back 254 too large
 * there (tests/oclgrind: "Oclgrind's zext of a vector compare"). PoCL and Intel were right
 * either way; this form has no comparison to mis-simulate and no select. */
static float8 log2Positive(float8 y) {
    const int8 bits = as_int8(y) + (0x3f800000 - 0x3f3504f3);
    const float8 e = convert_float8((bits >> 23) - 127);
    const float8 m = as_float8((bits & 0x007fffff) + 0x3f3504f3); /* [sqrt(1/2), sqrt(2)) */
    const float8 t = (m - 1.0f) / (m + 1.0f), t2 = t * t;
    const float8 p = 0.32059889797532520f;
    return e + t * (2.88539008177792680f +
                    t2 * (0.96179669392597560f + t2 * (0.57707801635558540f + t2 * (0.41219858311113244f + t2 * p))));
}

/* Eight floats from p, or the n < 8 that are left at the end of the image. */
static float8 loadTail(__global const float* p, int n) {
    float t[PP_FEATURE_VECTOR_WIDTH];
    for (int l = 0; l < PP_FEATURE_VECTOR_WIDTH; ++l) t[l] = l < n ? p[l] : 0.0f;
    return vload8(0, t);
}

/* Row j's share of the column DFT, for both kernels: with the row's sums R_j(kx) = Σ y
   e^{-2πi kx i/W} = rc - i rs (negative kx is its conjugate), adds R_j(kx) e^{-2πi ky j/H} to each
   kept coefficient (cy, sy: the row table's cos and sin of ky). */
static void addRowToDft(float2* coef, __global const float* row, const float* rc, const float* rs) {
    int c = 0;
    for (int ky = 0; ky <= FFT_ORDER; ++ky) {
        const float cy = row[3 + 2 * ky], sy = row[4 + 2 * ky];
        const int kmax = FFT_ORDER - ky;
        for (int kx = (ky == 0 ? 0 : -kmax); kx <= kmax; ++kx, ++c) {
            const int a = abs(kx);
            const float re = rc[a], im = kx < 0 ? rs[a] : -rs[a];
            coef[c] += (float2)(re * cy + im * sy, im * cy - re * sy);
        }
    }
}

__kernel void features(__global const float* images, __global const float* colTable,
                       __global const float* rowTable, const PpFeatureParams p,
                       __global float4* light, __global float* lumHist,
                       __global float* hueHist, __global float* fftMag, __global uint* nonFinite) {
    const uint probe = get_global_id(0);
    if (probe >= p.probeCount) return;
    const int W = p.width, H = p.height, PW = p.paddedWidth;
    __global const float* R = images + (size_t)probe * p.imageStride;
    __global const float* G = R + W * H;
    __global const float* B = G + W * H;
    __global const float* phiCos = colTable + 2 * (FFT_ORDER + 1) * PW;
    __global const float* phiSin = phiCos + PW;
    __global const float* mask = phiSin + PW;

    float lum[LUM_BINS];
    float hue[HUE_BINS];
    float2 coef[FFT_COUNT];
    for (int b = 0; b < LUM_BINS; ++b) lum[b] = 0.0f;
    for (int b = 0; b < HUE_BINS; ++b) hue[b] = 0.0f;
    for (int c = 0; c < FFT_COUNT; ++c) coef[c] = (float2)(0.0f, 0.0f);
    float fx = 0.0f, fy = 0.0f, fz = 0.0f, flux = 0.0f, sumY = 0.0f, greyMass = 0.0f;
    int8 bad = (int8)(0);

    for (int j = 0; j < H; ++j) {
        __global const float* row = rowTable + j * ROW_STRIDE;
        const float sinT = row[0], cosT = row[1], dOmega = row[2];
        float8 accCos[FFT_ORDER + 1], accSin[FFT_ORDER + 1];
        for (int k = 0; k <= FFT_ORDER; ++k) accCos[k] = accSin[k] = (float8)(0.0f);
        float8 accPhiCos = (float8)(0.0f), accPhiSin = (float8)(0.0f), accMin = (float8)(0.0f);

        for (int i = 0; i < W; i += PP_FEATURE_VECTOR_WIDTH) {
            const int o = j * W + i;
            const float8 m = ((__global const float8*)mask)[i / PP_FEATURE_VECTOR_WIDTH];
            const int8 live = m > 0.0f;
            /* Lanes past the row end read the next row (or nothing, at the very end of the
             * image): select them away. */
            const bool whole = i + PP_FEATURE_VECTOR_WIDTH <= W || j + 1 < H;
            const int left = W - i;
            const float8 r = select((float8)(0.0f), whole ? vload8(0, R + o) : loadTail(R + o, left), live);
            const float8 g = select((float8)(0.0f), whole ? vload8(0, G + o) : loadTail(G + o, left), live);
            const float8 b = select((float8)(0.0f), whole ? vload8(0, B + o) : loadTail(B + o, left), live);
            bad += isnan(r) | isinf(r) | isnan(g) | isinf(g) | isnan(b) | isinf(b);
            const float8 y = 0.2126f * r + 0.7152f * g + 0.0722f * b;

            /* Light vector and the row DFT for kx = 0..K (kx = 0 is Σ Y). */
            /* The tables are device buffers with rows of a multiple of 8 floats: aligned float8s. */
            __global const float8* col8 = (__global const float8*)colTable + i / PP_FEATURE_VECTOR_WIDTH;
            const int row8 = PW / PP_FEATURE_VECTOR_WIDTH;
            accPhiCos += y * col8[2 * (FFT_ORDER + 1) * row8];
            accPhiSin += y * col8[(2 * (FFT_ORDER + 1) + 1) * row8];
            for (int k = 0; k <= FFT_ORDER; ++k) {
                accCos[k] += y * col8[(2 * k) * row8];
                accSin[k] += y * col8[(2 * k + 1) * row8];
            }

            /* Luminance bin: log2 Y on the fixed range, Y = 0 in the first bin. */
            const float8 l2 = log2Positive(fmax(y, (float8)(FLT_MIN)));
            /* Clamped and floored in float, so the conversion is a plain truncation. */
            const float8 lbf = clamp(floor((l2 - p.lumMinLog2) * p.lumInvBinWidth), 0.0f, (float)(LUM_BINS - 1));
            const int8 lb = select(convert_int8(lbf), (int8)(0), y <= 0.0f);

            /* Hue in sextants [0, 6): chroma goes to its bin, the grey rest is spread later. */
            const float8 mx = fmax(r, fmax(g, b));
            const float8 mn = fmin(r, fmin(g, b));
            const float8 chroma = mx - mn;
            const float8 inv = select((float8)(0.0f), 1.0f / chroma, chroma > FLT_MIN);
            float8 h = select(select((r - g) * inv + 4.0f, (b - r) * inv + 2.0f, mx == g),
                              (g - b) * inv, mx == r);
            h = select(h, h + 6.0f, h < 0.0f);
            const int8 hb = convert_int8(clamp(floor(h * p.hueBinsPerUnit), 0.0f, (float)(HUE_BINS - 1)));
            accMin += mn * m;

            float lw[PP_FEATURE_VECTOR_WIDTH], cw[PP_FEATURE_VECTOR_WIDTH];
            int lumIdx[PP_FEATURE_VECTOR_WIDTH], hueIdx[PP_FEATURE_VECTOR_WIDTH];
            vstore8(m * dOmega, 0, lw);
            vstore8(chroma * dOmega, 0, cw);
            vstore8(lb, 0, lumIdx);
            vstore8(hb, 0, hueIdx);
            for (int l = 0; l < PP_FEATURE_VECTOR_WIDTH; ++l) {
                lum[lumIdx[l]] += lw[l];
                hue[hueIdx[l]] += cw[l];
            }
        }

        /* Row sums, then the column DFT: F(kx,ky) += R_j(kx) e^{-2πi ky j/H}. */
        float rc[FFT_ORDER + 1], rs[FFT_ORDER + 1];
        for (int k = 0; k <= FFT_ORDER; ++k) {
            rc[k] = dot(accCos[k].lo, (float4)(1.0f)) + dot(accCos[k].hi, (float4)(1.0f));
            rs[k] = dot(accSin[k].lo, (float4)(1.0f)) + dot(accSin[k].hi, (float4)(1.0f));
        }
        const float rowY = rc[0];
        const float pc = dot(accPhiCos.lo, (float4)(1.0f)) + dot(accPhiCos.hi, (float4)(1.0f));
        const float ps = dot(accPhiSin.lo, (float4)(1.0f)) + dot(accPhiSin.hi, (float4)(1.0f));
        fx += dOmega * sinT * pc;
        fy += dOmega * cosT * rowY;
        fz += dOmega * sinT * ps;
        flux += dOmega * rowY;
        sumY += rowY;
        greyMass += dOmega * (dot(accMin.lo, (float4)(1.0f)) + dot(accMin.hi, (float4)(1.0f)));

        addRowToDft(coef, row, rc, rs);
    }

    /* Normalise: histograms to mass 1, the DFT by Σ Y (that is, of Y/mean(Y) over W·H). */
    float lumMass = 0.0f, hueMass = greyMass;
    for (int b = 0; b < LUM_BINS; ++b) lumMass += lum[b];
    for (int b = 0; b < HUE_BINS; ++b) hueMass += hue[b];
    __global float* lo = lumHist + (size_t)probe * LUM_BINS;
    for (int b = 0; b < LUM_BINS; ++b) lo[b] = lum[b] / lumMass;
    __global float* ho = hueHist + (size_t)probe * HUE_BINS;
    if (hueMass > 0.0f) {
        const float grey = greyMass / HUE_BINS;
        for (int b = 0; b < HUE_BINS; ++b) ho[b] = (hue[b] + grey) / hueMass;
    } else {
        for (int b = 0; b < HUE_BINS; ++b) ho[b] = 1.0f / HUE_BINS;
    }
    __global float* fo = fftMag + (size_t)probe * FFT_COUNT;
    const float invY = sumY > 0.0f ? 1.0f / sumY : 0.0f;
    for (int c = 0; c < FFT_COUNT; ++c) fo[c] = hypot(coef[c].x, coef[c].y) * invY;
    vstore4((float4)(fx, fy, fz, flux), probe, (__global float*)light); /* not a vector literal stored: Oclgrind */
    const int4 b4 = bad.lo + bad.hi; /* each lane counted -1 per pixel with a bad channel */
    nonFinite[probe] = (uint)(-(b4.x + b4.y + b4.z + b4.w));
}

/* ---- The GPU path: one work-group of WG_SIZE work-items per probe (NDRange: probes *
 * WG_SIZE items, local size WG_SIZE, a power of two). Consecutive work-items read consecutive
 * pixels of a row (coalesced); each keeps partial light, DFT and grey sums in private memory,
 * which a fixed-order tree in local memory adds up at the end. The histograms live in local
 * memory without atomics: per tile of WG_SIZE pixels every work-item posts its pixel's bin and
 * weight, and the work-item that owns a bin adds that bin's weights in tile order, so a probe's
 * features are the same bits on every run. Same definitions and outputs as features(). */
#ifndef WG_SIZE
#define WG_SIZE 64
#endif
#define LUM_PER_ITEM ((LUM_BINS + WG_SIZE - 1) / WG_SIZE)
#define HUE_PER_ITEM ((HUE_BINS + WG_SIZE - 1) / WG_SIZE)

/* The sum of v over the work-group, in a fixed order; every work-item gets it. */
static float groupSum(__local float* red, float v) {
    const int lid = get_local_id(0);
    barrier(CLK_LOCAL_MEM_FENCE); /* the last call's readers are done with red */
    red[lid] = v;
    barrier(CLK_LOCAL_MEM_FENCE);
    for (int s = WG_SIZE / 2; s > 0; s >>= 1) {
        if (lid < s) red[lid] += red[lid + s];
        barrier(CLK_LOCAL_MEM_FENCE);
    }
    return red[0];
}

/* Adds the weights posted for each bin this work-item owns (bin = lid + q * WG_SIZE). */
static void addOwnedBins(__local const int* bin, __local const float* weight, float* acc, int bins, int per) {
    const int lid = get_local_id(0);
    for (int q = 0; q < per; ++q) {
        const int mine = lid + q * WG_SIZE;
        if (mine >= bins) break;
        float s = 0.0f;
        for (int e = 0; e < WG_SIZE; ++e) s += bin[e] == mine ? weight[e] : 0.0f;
        acc[q] += s;
    }
}

__kernel __attribute__((reqd_work_group_size(WG_SIZE, 1, 1))) void
features_wg(__global const float* images, __global const float* colTable, __global const float* rowTable,
            const PpFeatureParams p, __global float4* light, __global float* lumHist, __global float* hueHist,
            __global float* fftMag, __global uint* nonFinite) {
    const uint probe = get_group_id(0);
    const int lid = get_local_id(0);
    if (probe >= p.probeCount) return; /* the whole group leaves together */
    const int W = p.width, H = p.height, PW = p.paddedWidth;
    __global const float* R = images + (size_t)probe * p.imageStride;
    __global const float* G = R + W * H;
    __global const float* B = G + W * H;
    __global const float* phiCos = colTable + 2 * (FFT_ORDER + 1) * PW;
    __global const float* phiSin = phiCos + PW;

    __local int lumBin[WG_SIZE], hueBin[WG_SIZE];
    __local float lumW[WG_SIZE], hueW[WG_SIZE], red[WG_SIZE];
    float lumAcc[LUM_PER_ITEM], hueAcc[HUE_PER_ITEM];
    for (int q = 0; q < LUM_PER_ITEM; ++q) lumAcc[q] = 0.0f;
    for (int q = 0; q < HUE_PER_ITEM; ++q) hueAcc[q] = 0.0f;
    float2 coef[FFT_COUNT];
    for (int c = 0; c < FFT_COUNT; ++c) coef[c] = (float2)(0.0f, 0.0f);
    float fx = 0.0f, fy = 0.0f, fz = 0.0f, flux = 0.0f, sumY = 0.0f, greyMass = 0.0f;
    uint bad = 0;

    for (int j = 0; j < H; ++j) {
        __global const float* row = rowTable + j * ROW_STRIDE;
        const float sinT = row[0], cosT = row[1], dOmega = row[2];
        float rc[FFT_ORDER + 1], rs[FFT_ORDER + 1];
        for (int k = 0; k <= FFT_ORDER; ++k) rc[k] = rs[k] = 0.0f;
        float pc = 0.0f, ps = 0.0f, rowMin = 0.0f;
        for (int i0 = 0; i0 < W; i0 += WG_SIZE) {
            const int i = i0 + lid;
            const bool live = i < W;
            const int o = j * W + i;
            const float r = live ? R[o] : 0.0f, g = live ? G[o] : 0.0f, b = live ? B[o] : 0.0f;
            bad += (isnan(r) || isinf(r) || isnan(g) || isinf(g) || isnan(b) || isinf(b)) ? 1u : 0u;
            const float y = 0.2126f * r + 0.7152f * g + 0.0722f * b;
            if (live) {
                pc += y * phiCos[i];
                ps += y * phiSin[i];
                for (int k = 0; k <= FFT_ORDER; ++k) {
                    rc[k] += y * colTable[(2 * k) * PW + i];
                    rs[k] += y * colTable[(2 * k + 1) * PW + i];
                }
            }
            /* The bins exactly as features() finds them. */
            const float l2 = log2Positive((float8)(fmax(y, FLT_MIN))).s0;
            const float lbf = clamp(floor((l2 - p.lumMinLog2) * p.lumInvBinWidth), 0.0f, (float)(LUM_BINS - 1));
            const float mx = fmax(r, fmax(g, b)), mn = fmin(r, fmin(g, b)), chroma = mx - mn;
            const float inv = chroma > FLT_MIN ? 1.0f / chroma : 0.0f;
            float h = mx == r ? (g - b) * inv : mx == g ? (b - r) * inv + 2.0f : (r - g) * inv + 4.0f;
            if (h < 0.0f) h += 6.0f;
            rowMin += mn;
            lumBin[lid] = live ? (y <= 0.0f ? 0 : (int)lbf) : -1;
            lumW[lid] = dOmega;
            hueBin[lid] = live ? (int)clamp(floor(h * p.hueBinsPerUnit), 0.0f, (float)(HUE_BINS - 1)) : -1;
            hueW[lid] = chroma * dOmega;
            barrier(CLK_LOCAL_MEM_FENCE);
            addOwnedBins(lumBin, lumW, lumAcc, LUM_BINS, LUM_PER_ITEM);
            addOwnedBins(hueBin, hueW, hueAcc, HUE_BINS, HUE_PER_ITEM);
            barrier(CLK_LOCAL_MEM_FENCE); /* the tile is read before the next is posted */
        }
        /* This work-item's part of the row sums, then of the column DFT. */
        fx += dOmega * sinT * pc;
        fy += dOmega * cosT * rc[0];
        fz += dOmega * sinT * ps;
        flux += dOmega * rc[0];
        sumY += rc[0];
        greyMass += dOmega * rowMin;
        addRowToDft(coef, row, rc, rs);
    }

    /* The reduction, then the normalisation of features(). */
    fx = groupSum(red, fx);
    fy = groupSum(red, fy);
    fz = groupSum(red, fz);
    flux = groupSum(red, flux);
    sumY = groupSum(red, sumY);
    greyMass = groupSum(red, greyMass);
    const float badAll = groupSum(red, (float)bad);
    float ownedLum = 0.0f, ownedHue = 0.0f;
    for (int q = 0; q < LUM_PER_ITEM; ++q) ownedLum += lumAcc[q];
    for (int q = 0; q < HUE_PER_ITEM; ++q) ownedHue += hueAcc[q];
    const float lumMass = groupSum(red, ownedLum), hueMass = greyMass + groupSum(red, ownedHue);
    __global float* lo = lumHist + (size_t)probe * LUM_BINS;
    for (int q = 0; q < LUM_PER_ITEM; ++q)
        if (lid + q * WG_SIZE < LUM_BINS) lo[lid + q * WG_SIZE] = lumAcc[q] / lumMass;
    __global float* ho = hueHist + (size_t)probe * HUE_BINS;
    const float grey = greyMass / HUE_BINS;
    for (int q = 0; q < HUE_PER_ITEM; ++q)
        if (lid + q * WG_SIZE < HUE_BINS)
            ho[lid + q * WG_SIZE] = hueMass > 0.0f ? (hueAcc[q] + grey) / hueMass : 1.0f / HUE_BINS;
    __global float* fo = fftMag + (size_t)probe * FFT_COUNT;
    const float invY = sumY > 0.0f ? 1.0f / sumY : 0.0f;
    for (int c = 0; c < FFT_COUNT; ++c) {
        const float re = groupSum(red, coef[c].x), im = groupSum(red, coef[c].y);
        if (lid == 0) fo[c] = hypot(re, im) * invY;
    }
    if (lid == 0) {
        vstore4((float4)(fx, fy, fz, flux), probe, (__global float*)light); /* not a vector literal stored: Oclgrind */
        nonFinite[probe] = (uint)badAll;
    }
}
