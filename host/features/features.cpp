// Host side of the features stage: tables, batching, dispatch to the kernel or the twin.
#include "features/features.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <numeric>
#include <string>

#include "core/errors.hpp"
#include "core/parallel.hpp"
#include "probeplace/shared_types.h"

namespace pp {

static_assert(sizeof(PpFeatureParams) == 32, "PpFeatureParams must match kernels/features.cl");

std::vector<FftCoefficient> fftCoefficients(int order) {
    std::vector<FftCoefficient> out;
    for (int ky = 0; ky <= order; ++ky) {
        int kmax = order - ky;
        for (int kx = (ky == 0 ? 0 : -kmax); kx <= kmax; ++kx)
            out.push_back({kx, ky});
    }
    return out;
}

void FeatureSet::resize(size_t n) {
    count = n;
    light.resize(n * 4);
    lum.resize(n * settings.lumBins);
    hue.resize(n * settings.hueBins);
    fft.resize(n * settings.fftCount());
}

double pixelSolidAngle(int j, int width, int height) {
    const double t0 = std::numbers::pi * j / height, t1 = std::numbers::pi * (j + 1) / height;
    return 2.0 * std::numbers::pi / width * (std::cos(t0) - std::cos(t1));
}

namespace {

void checkSettings(const FeatureSettings& s, int width, int height) {
    if (width < 1 || height < 1)
        throw InputError("features: expected an image of at least 1x1 pixels, got " + std::to_string(width) +
                         "x" + std::to_string(height));
    if (s.lumBins < 2 || s.lumBins > 256 || s.hueBins < 2 || s.hueBins > 360)
        throw InputError("features: expected 2..256 luminance and 2..360 hue bins");
    if (s.fftOrder < 0 || s.fftOrder > 16) throw InputError("features: expected an FFT order K in 0..16");
    if (!(s.lumMaxLog2 > s.lumMinLog2)) throw InputError("features: expected lum_max_log2 > lum_min_log2");
}

// Probes per launch. Batches bound the device memory: about 64 MiB of pixels at a time. The
// pixels are read in place where the device shares host memory (a CPU device) and each batch
// starts at an address aligned as the device requires (Device::wrap), as it does in a
// PixelBuffer when the batch is a multiple of `unit` probes; elsewhere the batch is copied.
size_t featureBatch(size_t probeBytes, size_t alignment) {
    const size_t unit = std::max<size_t>(alignment, 1) / std::gcd(std::max<size_t>(alignment, 1), probeBytes);
    const size_t batch = std::max<size_t>(1, (64u << 20) / probeBytes);
    return std::max(unit, batch / unit * unit);
}

// A probe's twin features, rounded to float, as entry k of out.
void storeTwin(const FeatureTwin& t, FeatureSet& out, size_t k) {
    const FeatureSettings& s = out.settings;
    const int nf = s.fftCount();
    for (int c = 0; c < 4; ++c)
        out.light[k * 4 + c] = float(t.light[c]);
    for (int b = 0; b < s.lumBins; ++b)
        out.lum[k * s.lumBins + b] = float(t.lum[b]);
    for (int b = 0; b < s.hueBins; ++b)
        out.hue[k * s.hueBins + b] = float(t.hue[b]);
    for (int c = 0; c < nf; ++c)
        out.fft[k * nf + c] = float(t.fft[c]);
}

} // namespace

FeatureTwin featuresTwin(const float* image, int W, int H, const FeatureSettings& s) {
    const double pi = std::numbers::pi;
    const int K = s.fftOrder;
    const auto coefs = fftCoefficients(K);
    FeatureTwin t{{0, 0, 0, 0},
                  std::vector<double>(s.lumBins),
                  std::vector<double>(s.hueBins),
                  std::vector<double>(coefs.size())};
    std::vector<double> re(coefs.size()), im(coefs.size());
    const float *R = image, *G = image + size_t(W) * H, *B = image + 2 * size_t(W) * H;
    double sumY = 0, grey = 0;
    std::vector<double> rowRe(K + 1), rowIm(K + 1);
    for (int j = 0; j < H; ++j) {
        const double theta = pi * (j + 0.5) / H, dOmega = pixelSolidAngle(j, W, H);
        std::fill(rowRe.begin(), rowRe.end(), 0.0);
        std::fill(rowIm.begin(), rowIm.end(), 0.0);
        for (int i = 0; i < W; ++i) {
            const size_t o = size_t(j) * W + i;
            const double r = R[o], g = G[o], b = B[o];
            const double y = 0.2126 * r + 0.7152 * g + 0.0722 * b;
            const double phi = 2 * pi * (i + 0.5) / W;
            t.light[0] += std::sin(theta) * std::cos(phi) * y * dOmega;
            t.light[1] += std::cos(theta) * y * dOmega;
            t.light[2] += std::sin(theta) * std::sin(phi) * y * dOmega;
            t.light[3] += y * dOmega;
            sumY += y;
            for (int kx = 0; kx <= K; ++kx) {
                const double a = 2 * pi * kx * i / W;
                rowRe[kx] += y * std::cos(a);
                rowIm[kx] -= y * std::sin(a);
            }
            int lb = 0;
            if (y > 0)
                lb = int(
                    std::floor((std::log2(y) - s.lumMinLog2) * s.lumBins / (s.lumMaxLog2 - s.lumMinLog2)));
            t.lum[std::clamp(lb, 0, s.lumBins - 1)] += dOmega;
            const double mx = std::max({r, g, b}), mn = std::min({r, g, b}), c = mx - mn;
            double h = 0;
            if (c > 0) h = mx == r ? (g - b) / c : mx == g ? (b - r) / c + 2 : (r - g) / c + 4;
            if (h < 0) h += 6;
            t.hue[std::clamp(int(std::floor(h * s.hueBins / 6.0)), 0, s.hueBins - 1)] += c * dOmega;
            grey += mn * dOmega;
        }
        // Column DFT over the rows: F(kx,ky) += R_j(kx) e^{-2πi ky j/H}; R_j(-kx) = conj R_j(kx).
        for (size_t k = 0; k < coefs.size(); ++k) {
            const int a = std::abs(coefs[k].kx);
            const double rr = rowRe[a], ri = coefs[k].kx < 0 ? -rowIm[a] : rowIm[a];
            const double ang = 2 * pi * coefs[k].ky * j / H, cy = std::cos(ang), sy = std::sin(ang);
            re[k] += rr * cy + ri * sy;
            im[k] += ri * cy - rr * sy;
        }
    }
    double lumMass = 0, hueMass = grey;
    for (double v : t.lum)
        lumMass += v;
    for (double v : t.hue)
        hueMass += v;
    for (double& v : t.lum)
        v /= lumMass;
    for (double& v : t.hue)
        v = hueMass > 0 ? (v + grey / s.hueBins) / hueMass : 1.0 / s.hueBins;
    for (size_t k = 0; k < coefs.size(); ++k)
        t.fft[k] = sumY > 0 ? std::hypot(re[k], im[k]) / sumY : 0.0;
    return t;
}

FeaturePath featurePath(const DeviceInfo& info) {
    const char* forced = std::getenv("PROBEPLACE_FEATURES_KERNEL");
    const std::string f = forced ? forced : "";
    if (f == "workgroup") return FeaturePath::WorkGroup;
    if (f == "item") return FeaturePath::PerItem;
    if (!f.empty())
        throw InputError("PROBEPLACE_FEATURES_KERNEL '" + f + "': expected item or workgroup (or unset)");
    return info.isGpu && info.maxWorkGroupSize >= kFeatureGroupSize ? FeaturePath::WorkGroup
                                                                    : FeaturePath::PerItem;
}

void computeFeatures(Device& device, const float* images, size_t n, int W, int H, FeatureSet& out,
                     size_t first) {
    const FeatureSettings& s = out.settings;
    checkSettings(s, W, H);
    if (out.count < first + n) throw std::logic_error("computeFeatures: FeatureSet too small");
    const size_t stride = size_t(3) * W * H;
    const int nf = s.fftCount();
    auto nonFiniteError = [](size_t bad) {
        return InputError("features: " + std::to_string(bad) +
                          " pixel(s) hold NaN or Inf; expected finite radiance");
    };

    if (device.isReference()) {
        // Counted per pixel, as the kernel does: a pixel with any bad channel counts once.
        size_t bad = 0;
        for (size_t k = 0; k < n; ++k)
            for (size_t q = 0; q < size_t(W) * H; ++q) {
                const float* px = images + k * stride + q;
                bad += !std::isfinite(px[0]) || !std::isfinite(px[size_t(W) * H]) ||
                       !std::isfinite(px[2 * size_t(W) * H]);
            }
        if (bad) throw nonFiniteError(bad);
        // One probe's twin does not depend on another's: the probes are spread over the threads.
        parallelFor(n, 0, [&](size_t begin, size_t end) {
            for (size_t k = begin; k < end; ++k)
                storeTwin(featuresTwin(images + k * stride, W, H, s), out, first + k);
        });
        return;
    }

    // Tables in float64, rounded once: per column the DFT twiddles, cos φ, sin φ and the mask;
    // per row sin θ, cos θ, ΔΩ and the row twiddles.
    const double pi = std::numbers::pi;
    const int K = s.fftOrder, VW = PP_FEATURE_VECTOR_WIDTH;
    const int PW = (W + VW - 1) / VW * VW;
    std::vector<float> col(size_t(2 * (K + 1) + 3) * PW, 0.0f);
    for (int i = 0; i < W; ++i) {
        for (int k = 0; k <= K; ++k) {
            const double a = 2 * pi * double(k) * i / W;
            col[size_t(2 * k) * PW + i] = float(std::cos(a));
            col[size_t(2 * k + 1) * PW + i] = float(std::sin(a));
        }
        const double phi = 2 * pi * (i + 0.5) / W;
        col[size_t(2 * (K + 1)) * PW + i] = float(std::cos(phi));
        col[size_t(2 * (K + 1) + 1) * PW + i] = float(std::sin(phi));
        col[size_t(2 * (K + 1) + 2) * PW + i] = 1.0f;
    }
    const int rowStride = 3 + 2 * (K + 1);
    std::vector<float> rows(size_t(rowStride) * H);
    for (int j = 0; j < H; ++j) {
        const double theta = pi * (j + 0.5) / H;
        float* r = rows.data() + size_t(j) * rowStride;
        r[0] = float(std::sin(theta));
        r[1] = float(std::cos(theta));
        r[2] = float(pixelSolidAngle(j, W, H));
        for (int k = 0; k <= K; ++k) {
            const double a = 2 * pi * double(k) * j / H;
            r[3 + 2 * k] = float(std::cos(a));
            r[4 + 2 * k] = float(std::sin(a));
        }
    }
    const FeaturePath path = featurePath(device.info());
    const std::string options =
        "-DLUM_BINS=" + std::to_string(s.lumBins) + " -DHUE_BINS=" + std::to_string(s.hueBins) +
        " -DFFT_ORDER=" + std::to_string(K) + " -DWG_SIZE=" + std::to_string(kFeatureGroupSize);
    Kernel<Buffer<float>, Buffer<float>, Buffer<float>, PpFeatureParams, Buffer<float>, Buffer<float>,
           Buffer<float>, Buffer<float>, Buffer<pp_uint>>
        kernel(device, "features.cl", path == FeaturePath::WorkGroup ? "features_wg" : "features", options);
    const Buffer<float> colBuf = device.upload(col), rowBuf = device.upload(rows);

    const size_t batch = featureBatch(stride * sizeof(float), device.info().baseAddressAlignment);
    size_t bad = 0;
    std::vector<pp_uint> badPerProbe;
    for (size_t start = 0; start < n; start += batch) {
        const size_t m = std::min(batch, n - start);
        const Buffer<float> img = device.wrap(images + start * stride, m * stride);
        const auto badBuf = device.allocate<pp_uint>(m);
        const auto light = device.allocate<float>(m * 4), lum = device.allocate<float>(m * s.lumBins),
                   hue = device.allocate<float>(m * s.hueBins), fft = device.allocate<float>(m * nf);
        const PpFeatureParams p{W,
                                H,
                                PW,
                                pp_uint(m),
                                s.lumMinLog2,
                                s.lumBins / (s.lumMaxLog2 - s.lumMinLog2),
                                s.hueBins / 6.0f,
                                pp_uint(stride)};
        // Per item: one work-item per work-group on a CPU device, so PoCL keeps one probe's private
        // histograms and DFT sums in L1 instead of a work-group's worth of them (bench_kernels:
        // 86-101 -> 30-36 us a 128x64 probe). Per group: a work-group per probe.
        const Launch launch = path == FeaturePath::WorkGroup
                                  ? Launch{m * kFeatureGroupSize, kFeatureGroupSize}
                                  : Launch{m, device.info().isCpu ? 1u : 0u};
        kernel.run(launch, img, colBuf, rowBuf, p, light, lum, hue, fft, badBuf);
        badPerProbe.resize(m);
        device.download(badBuf, badPerProbe.data(), m);
        for (auto b : badPerProbe)
            bad += b;
        const size_t at = first + start;
        device.download(light, out.light.data() + at * 4, m * 4);
        device.download(lum, out.lum.data() + at * s.lumBins, m * s.lumBins);
        device.download(hue, out.hue.data() + at * s.hueBins, m * s.hueBins);
        device.download(fft, out.fft.data() + at * nf, m * nf);
    }
    if (bad) throw nonFiniteError(bad);
}

} // namespace pp
