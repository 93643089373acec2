/* emd.cl — earth mover's distances between unit-mass histograms (docs/design.md, "Distances").
 * In:  hist [count][BINS] (-D BINS), pairs (a, b) as uint2 indices into hist.
 * Out: one distance per pair, in units of binWidth (stops for luminance,
 *      degrees for hue).
 * emd_linear:   Σ_k |C_a(k) − C_b(k)| · binWidth, C the cumulative sums.
 * emd_circular: with D_k = C_a(k) − C_b(k), Σ_k |D_k − median(D)| · binWidth
 *               (Rabin, Delon & Gousseau). Any value between the two middle D's
 *               minimises the sum; the lower median is found by selection.
 * NDRange: 1-D, one work-item per pair.
 * Twin: emdLinearTwin() and emdCircularTwin() in host/match/distances.cpp. */

__kernel void emd_linear(__global const float* hist, __global const uint2* pairs, const uint pairCount,
                         const float binWidth, __global float* out) {
    const uint k = get_global_id(0);
    if (k >= pairCount) return;
    const uint2 ab = pairs[k];
    __global const float* a = hist + (size_t)ab.x * BINS;
    __global const float* b = hist + (size_t)ab.y * BINS;
    float d = 0.0f, sum = 0.0f;
    for (int i = 0; i < BINS; ++i) {
        d += a[i] - b[i];
        sum += fabs(d);
    }
    out[k] = sum * binWidth;
}

__kernel void emd_circular(__global const float* hist, __global const uint2* pairs, const uint pairCount,
                           const float binWidth, __global float* out) {
    const uint k = get_global_id(0);
    if (k >= pairCount) return;
    const uint2 ab = pairs[k];
    __global const float* a = hist + (size_t)ab.x * BINS;
    __global const float* b = hist + (size_t)ab.y * BINS;
    float D[BINS], S[BINS];
    float d = 0.0f;
    for (int i = 0; i < BINS; ++i) {
        d += a[i] - b[i];
        D[i] = S[i] = d;
    }
    /* Wirth's selection of the (BINS-1)/2-th smallest value, in place in S. */
    const int want = (BINS - 1) / 2;
    int lo = 0, hi = BINS - 1;
    while (lo < hi) {
        const float x = S[want];
        int i = lo, j = hi;
        do {
            while (S[i] < x) ++i;
            while (x < S[j]) --j;
            if (i <= j) {
                const float t = S[i];
                S[i] = S[j];
                S[j] = t;
                ++i;
                --j;
            }
        } while (i <= j);
        if (j < want) lo = i;
        if (want < i) hi = j;
    }
    const float median = S[want];
    float sum = 0.0f;
    for (int i = 0; i < BINS; ++i) sum += fabs(D[i] - median);
    out[k] = sum * binWidth;
}
