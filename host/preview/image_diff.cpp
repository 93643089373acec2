// Image differences and tone mapping of the preview; see image_diff.hpp.
#include "preview/image_diff.hpp"

#include <algorithm>
#include <cmath>

namespace pp {

namespace {
double lum(const std::vector<float>& p, size_t plane, size_t k) {
    return 0.2126 * p[k] + 0.7152 * p[plane + k] + 0.0722 * p[2 * plane + k];
}

double meanLum(const std::vector<float>& p, size_t plane) {
    double s = 0;
    for (size_t k = 0; k < plane; ++k)
        s += lum(p, plane, k);
    return plane ? s / double(plane) : 0.0;
}

unsigned char srgb8(double v) {
    v = std::clamp(v, 0.0, 1.0);
    const double s = v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
    return (unsigned char)std::lround(255.0 * s);
}
} // namespace

double relativeL2(const std::vector<float>& a, const std::vector<float>& ref) {
    double d = 0, r = 0;
    for (size_t k = 0; k < ref.size(); ++k) {
        d += double(a[k] - ref[k]) * double(a[k] - ref[k]);
        r += double(ref[k]) * double(ref[k]);
    }
    return r > 0 ? std::sqrt(d / r) : (d > 0 ? 1.0 : 0.0);
}

float viewExposure(const std::vector<float>& ref, int width, int height) {
    const double m = meanLum(ref, size_t(width) * height);
    return m > 0 ? float(0.18 / m) : 1.0f;
}

std::vector<unsigned char> toneMap(const std::vector<float>& p, int width, int height, float exposure) {
    const size_t plane = size_t(width) * height;
    std::vector<unsigned char> out(3 * plane);
    for (size_t k = 0; k < plane; ++k) {
        const double y = exposure * lum(p, plane, k);
        const double scale = y > 0 ? exposure / (1.0 + y) : 0.0; // Reinhard on luminance
        for (int c = 0; c < 3; ++c)
            out[3 * k + c] = srgb8(p[c * plane + k] * scale);
    }
    return out;
}

std::vector<float> blockMean(const std::vector<float>& p, int width, int height, int block) {
    const int bw = width / block, bh = height / block;
    const size_t plane = size_t(width) * height, bplane = size_t(bw) * bh;
    std::vector<float> out(3 * bplane, 0.0f);
    const float inv = 1.0f / float(block * block);
    for (int c = 0; c < 3; ++c)
        for (int j = 0; j < bh * block; ++j)
            for (int i = 0; i < bw * block; ++i)
                out[c * bplane + size_t(j / block) * bw + size_t(i / block)] +=
                    inv * p[c * plane + size_t(j) * width + i];
    return out;
}

std::vector<unsigned char> heatMap(const std::vector<float>& a, const std::vector<float>& ref, int width,
                                   int height, int block, float scale, double* mean) {
    const int bw = width / block, bh = height / block;
    const size_t bplane = size_t(bw) * bh;
    const std::vector<float> ba = blockMean(a, width, height, block),
                             br = blockMean(ref, width, height, block);
    const double m = meanLum(br, bplane);
    std::vector<unsigned char> out(3 * size_t(width) * height, 0);
    double sum = 0;
    for (size_t k = 0; k < bplane; ++k) {
        const double e = m > 0 ? std::fabs(lum(ba, bplane, k) - lum(br, bplane, k)) / m : 0.0;
        sum += e;
        const double t = std::clamp(e / scale, 0.0, 1.0);
        // Dark blue, red, yellow, white: brightness grows with the error.
        const double r = std::clamp(3.0 * t, 0.0, 1.0), g = std::clamp(3.0 * t - 1.0, 0.0, 1.0);
        const double b =
            std::min(1.0, std::clamp(0.25 * (1.0 - 3.0 * t), 0.0, 1.0) + std::clamp(3.0 * t - 2.0, 0.0, 1.0));
        const int bi = int(k % bw), bj = int(k / bw);
        for (int j = bj * block; j < (bj + 1) * block; ++j)
            for (int i = bi * block; i < (bi + 1) * block; ++i) {
                unsigned char* o = &out[3 * (size_t(j) * width + i)];
                o[0] = (unsigned char)std::lround(255 * r);
                o[1] = (unsigned char)std::lround(255 * g);
                o[2] = (unsigned char)std::lround(255 * b);
            }
    }
    if (mean) *mean = bplane ? sum / double(bplane) : 0.0;
    return out;
}

} // namespace pp
