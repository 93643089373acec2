// Host side of probe matching: the device buffers, dispatch, and the float64 twins.
#include "match/distances.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "probeplace/shared_types.h"

namespace pp {

std::vector<float> fftWeights(int order, float base) {
    std::vector<float> w;
    for (const auto& c : fftCoefficients(order))
        w.push_back(float(std::pow(double(base), c.order())));
    return w;
}

float PairDistances::normalized(size_t k, const MatchSettings& s, float weight) const {
    const float scale = s.aggressiveness / weight;
    float d = std::max(lum[k] / (s.tauLum * scale), fft[k] / (s.tauFft * scale));
    if (!hue.empty()) d = std::max(d, hue[k] / (s.tauHue * scale));
    return d;
}

double emdLinearTwin(const float* a, const float* b, int bins, double width) {
    double d = 0, sum = 0;
    for (int i = 0; i < bins; ++i) {
        d += double(a[i]) - double(b[i]);
        sum += std::fabs(d);
    }
    return sum * width;
}

double emdCircularTwin(const float* a, const float* b, int bins, double width) {
    std::vector<double> D(bins);
    double d = 0;
    for (int i = 0; i < bins; ++i)
        D[i] = d += double(a[i]) - double(b[i]);
    std::vector<double> S = D;
    std::nth_element(S.begin(), S.begin() + (bins - 1) / 2, S.end());
    const double median = S[(bins - 1) / 2];
    double sum = 0;
    for (double v : D)
        sum += std::fabs(v - median);
    return sum * width;
}

double fftDistanceTwin(const float* a, const float* b, const std::vector<float>& w) {
    double sum = 0;
    for (size_t i = 0; i < w.size(); ++i) {
        const double d = double(a[i]) - double(b[i]);
        sum += d * d * w[i];
    }
    return sum;
}

DistanceEngine::DistanceEngine(std::shared_ptr<Device> device, const FeatureSet& f, const MatchSettings& s)
    : device_(std::move(device)), features_(f), weights_(fftWeights(f.settings.fftOrder, s.fftWeightBase)) {
    if (device_->isReference()) return;
    lum_ = device_->upload(f.lum);
    hue_ = device_->upload(f.hue);
    fft_ = device_->upload(f.fft);
    weight_ = device_->upload(weights_);
}

PairDistances DistanceEngine::compute(const std::vector<IndexPair>& pairs, bool withHue) const {
    const FeatureSettings& s = features_.settings;
    const size_t n = pairs.size();
    for (const auto& p : pairs)
        if (p[0] >= features_.count || p[1] >= features_.count)
            throw std::invalid_argument("distances: pair index beyond the " +
                                        std::to_string(features_.count) + " probes");
    PairDistances out;
    out.lum.resize(n);
    out.fft.resize(n);
    if (withHue) out.hue.resize(n);
    if (device_->isReference()) {
        for (size_t k = 0; k < n; ++k) {
            const auto [a, b] = pairs[k];
            out.lum[k] =
                float(emdLinearTwin(features_.lumOf(a), features_.lumOf(b), s.lumBins, s.lumBinWidth()));
            if (withHue)
                out.hue[k] = float(
                    emdCircularTwin(features_.hueOf(a), features_.hueOf(b), s.hueBins, s.hueBinWidth()));
            out.fft[k] = float(fftDistanceTwin(features_.fftOf(a), features_.fftOf(b), weights_));
        }
        return out;
    }
    if (n == 0) return out;
    Device& dev = *device_;
    const Buffer<IndexPair> pairBuf = dev.upload(pairs);
    const auto result = dev.allocate<float>(n);
    auto emd = [&](const char* name, const Buffer<float>& hist, int bins, float width,
                   std::vector<float>& dst) {
        Kernel<Buffer<float>, Buffer<IndexPair>, pp_uint, float, Buffer<float>> k(
            dev, "emd.cl", name, "-DBINS=" + std::to_string(bins));
        k.run({n}, hist, pairBuf, pp_uint(n), width, result);
        dev.download(result, dst.data(), n);
    };
    emd("emd_linear", lum_, s.lumBins, s.lumBinWidth(), out.lum);
    if (withHue) emd("emd_circular", hue_, s.hueBins, s.hueBinWidth(), out.hue);
    Kernel<Buffer<float>, Buffer<float>, Buffer<IndexPair>, pp_uint, Buffer<float>> k(
        dev, "fft_distance.cl", "fft_distance", "-DCOUNT=" + std::to_string(s.fftCount()));
    k.run({n}, fft_, weight_, pairBuf, pp_uint(n), result);
    dev.download(result, out.fft.data(), n);
    return out;
}

} // namespace pp
