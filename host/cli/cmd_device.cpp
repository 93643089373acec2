// `probeplace devices`, `features` and `distance`: the small commands for
// people debugging a placement.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>

#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/options.hpp"
#include "core/errors.hpp"
#include "core/image.hpp"
#include "features/features.hpp"
#include "match/distances.hpp"

namespace pp::cli {

void addDevicesCommand(CLI::App& app) {
    auto* cmd = app.add_subcommand("devices", "List OpenCL platforms and devices");
    auto json = std::make_shared<bool>(false);
    cmd->add_flag("--json", *json, "machine-readable output");
    cmd->callback([json] {
        auto list = listDevices();
        if (*json) {
            nlohmann::json out = nlohmann::json::array();
            for (const auto& d : list)
                out.push_back({{"index", d.index},
                               {"platform", d.platform},
                               {"name", d.name},
                               {"vendor", d.vendor},
                               {"version", d.version},
                               {"driver", d.driver},
                               {"compute_units", d.computeUnits},
                               {"global_memory", d.globalMemory},
                               {"fp64", d.fp64},
                               {"type", d.isGpu   ? "gpu"
                                        : d.isCpu ? "cpu"
                                                  : "other"}});
            std::cout << out.dump(2) << "\n";
            return;
        }
        if (list.empty())
            std::cout << "no OpenCL device found; install PoCL (apt-get install pocl-opencl-icd) or use "
                         "--device reference\n";
        for (const auto& d : list)
            std::printf("%d  %s  [%s]\n   vendor %s, %s, driver %s\n   %u compute units, %.1f GiB, fp64 %s\n",
                        d.index, d.name.c_str(), d.platform.c_str(), d.vendor.c_str(), d.version.c_str(),
                        d.driver.c_str(), d.computeUnits, d.globalMemory / double(1ull << 30),
                        d.fp64 ? "yes" : "no");
        std::printf("reference  float64 C++ twins of every kernel (no OpenCL)\n");
    });
}

namespace {

// Features of image files, probe k from files[k]; all must have one size.
FeatureSet featuresOf(Device& device, const std::vector<std::string>& files, const FeatureSettings& s) {
    std::vector<PlanarImage> images;
    for (const auto& f : files) {
        size_t clamped = 0;
        images.push_back(readImage(f, &clamped));
        if (clamped)
            std::fprintf(stderr, "probeplace: %s: %zu negative value(s) clamped to 0\n", f.c_str(), clamped);
        if (images.back().width != images.front().width || images.back().height != images.front().height)
            throw InputError(f + ": expected the size of " + files.front() + " (" +
                             std::to_string(images.front().width) + "x" +
                             std::to_string(images.front().height) + ")");
    }
    FeatureSet set;
    set.settings = s;
    set.resize(images.size());
    for (size_t k = 0; k < images.size(); ++k)
        computeFeatures(device, images[k].pixels.data(), 1, images[k].width, images[k].height, set, k);
    return set;
}

} // namespace

void addFeaturesCommand(CLI::App& app) {
    auto* cmd = app.add_subcommand("features", "Print one probe image's features (docs/design.md)");
    struct State {
        std::string image;
        bool json = false;
        DeviceGroup device;
        MatchGroup opts;
    };
    auto st = std::make_shared<State>();
    cmd->add_option("IMAGE", st->image, "an equirect HDR image (EXR or anything OpenImageIO reads)")
        ->required();
    cmd->add_flag("--json", st->json, "machine-readable output");
    st->device.add(*cmd);
    st->opts.add(*cmd);
    cmd->callback([st] {
        st->opts.validate();
        auto device = Device::open(st->device.selector());
        const FeatureSet f = featuresOf(*device, {st->image}, st->opts.features);
        const FeatureSettings& s = f.settings;
        const auto coefs = fftCoefficients(s.fftOrder);
        if (st->json) {
            nlohmann::json c = nlohmann::json::array();
            for (size_t k = 0; k < coefs.size(); ++k)
                c.push_back({{"kx", coefs[k].kx}, {"ky", coefs[k].ky}, {"magnitude", f.fft[k]}});
            nlohmann::json out = {
                {"light_vector", {f.light[0], f.light[1], f.light[2]}},
                {"flux", f.light[3]},
                {"luminance_histogram",
                 {{"bins", s.lumBins},
                  {"min_log2", s.lumMinLog2},
                  {"max_log2", s.lumMaxLog2},
                  {"values", std::vector<float>(f.lum.begin(), f.lum.end())}}},
                {"hue_histogram",
                 {{"bins", s.hueBins}, {"values", std::vector<float>(f.hue.begin(), f.hue.end())}}},
                {"fft", {{"order", s.fftOrder}, {"coefficients", c}}},
                {"device", device->description()}};
            std::cout << out.dump(2) << "\n";
            return;
        }
        std::printf("%s  (device: %s)\n", st->image.c_str(), device->description().c_str());
        std::printf("light vector f = (%.6g, %.6g, %.6g), |f| / flux = %.4f, flux = %.6g\n", f.light[0],
                    f.light[1], f.light[2],
                    std::sqrt(double(f.light[0]) * f.light[0] + double(f.light[1]) * f.light[1] +
                              double(f.light[2]) * f.light[2]) /
                        std::max(1e-30, double(f.light[3])),
                    f.light[3]);
        std::printf("luminance histogram, %d bins of %.2f stops from %g:\n ", s.lumBins, s.lumBinWidth(),
                    s.lumMinLog2);
        for (int b = 0; b < s.lumBins; ++b)
            if (f.lum[b] > 1e-4f) std::printf(" [%+.1f]%.3f", s.lumMinLog2 + b * s.lumBinWidth(), f.lum[b]);
        std::printf("\nhue histogram, %d bins of %.0f degrees:\n ", s.hueBins, s.hueBinWidth());
        for (int b = 0; b < s.hueBins; ++b)
            std::printf(" %.3f", f.hue[b]);
        std::printf("\nFFT magnitudes, |kx|+|ky| <= %d:\n", s.fftOrder);
        for (size_t k = 0; k < coefs.size(); ++k)
            std::printf("  (%+d,%d) %.5f%s", coefs[k].kx, coefs[k].ky, f.fft[k], k % 6 == 5 ? "\n" : "");
        std::printf("\n");
    });
}

void addDistanceCommand(CLI::App& app) {
    auto* cmd = app.add_subcommand("distance",
                                   "Compare two probe images with the matching distances (docs/design.md)");
    struct State {
        std::string a, b;
        bool json = false;
        DeviceGroup device;
        MatchGroup opts;
    };
    auto st = std::make_shared<State>();
    cmd->add_option("A", st->a, "first probe image")->required();
    cmd->add_option("B", st->b, "second probe image")->required();
    cmd->add_flag("--json", st->json, "machine-readable output");
    st->device.add(*cmd);
    st->opts.add(*cmd);
    cmd->callback([st] {
        const MatchSettings m = st->opts.settings();
        auto device = Device::open(st->device.selector());
        const FeatureSet f = featuresOf(*device, {st->a, st->b}, st->opts.features);
        DistanceEngine engine(device, f, m);
        const PairDistances d = engine.compute({{0u, 1u}}, true);
        const float D = d.normalized(0, m);
        if (st->json) {
            nlohmann::json out = {{"emd_luminance", d.lum[0]},
                                  {"emd_hue", d.hue[0]},
                                  {"fft_distance", d.fft[0]},
                                  {"normalized", D},
                                  {"match", D <= 1.0f},
                                  {"settings",
                                   {{"fft_weight_base", m.fftWeightBase},
                                    {"fft_order", f.settings.fftOrder},
                                    {"tau_lum", m.tauLum},
                                    {"tau_hue", m.tauHue},
                                    {"tau_fft", m.tauFft},
                                    {"aggressiveness", m.aggressiveness},
                                    {"lum_bins", f.settings.lumBins},
                                    {"hue_bins", f.settings.hueBins}}},
                                  {"device", device->description()}};
            std::cout << out.dump(2) << "\n";
            return;
        }
        std::printf("luminance EMD %.4f stops (tau %.3g)\nhue EMD       %.4f degrees (tau %.3g)\n"
                    "FFT distance  %.6f (tau %.3g, c = %.2f)\nnormalized D  %.4f: %s\n",
                    d.lum[0], m.tauLum * m.aggressiveness, d.hue[0], m.tauHue * m.aggressiveness, d.fft[0],
                    m.tauFft * m.aggressiveness, m.fftWeightBase, D, D <= 1.0f ? "match" : "no match");
    });
}

} // namespace pp::cli
