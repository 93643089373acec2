/* fft_distance.cl — the paper's FFT magnitude distance (docs/design.md, "Distances").
 * In:  mag [count][COUNT] (-D COUNT), weight [COUNT] = c^M of each coefficient,
 *      pairs (a, b) as uint2 indices into mag.
 * Out: Σ_i (|a_i| − |b_i|)² c^M(i) per pair, over the half plane that is stored.
 * NDRange: 1-D, one work-item per pair.
 * Twin: fftDistanceTwin() in host/match/distances.cpp. */

__kernel void fft_distance(__global const float* mag, __global const float* weight,
                           __global const uint2* pairs, const uint pairCount, __global float* out) {
    const uint k = get_global_id(0);
    if (k >= pairCount) return;
    const uint2 ab = pairs[k];
    __global const float* a = mag + (size_t)ab.x * COUNT;
    __global const float* b = mag + (size_t)ab.y * COUNT;
    float sum = 0.0f;
    for (int i = 0; i < COUNT; ++i) {
        const float d = a[i] - b[i];
        sum += d * d * weight[i];
    }
    out[k] = sum;
}
