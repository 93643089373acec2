// See denoiser.hpp. The declarations below follow OIDN's C API (include/OpenImageDenoise/oidn.h,
// version 2): opaque handles, the CPU device type 1, the FLOAT3 format 3, and error code 0 for none.
#include "core/denoiser.hpp"

#include <dlfcn.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <system_error>
#include <type_traits>
#include <vector>

#include "core/data_dir.hpp"

namespace pp {

namespace {

constexpr const char* kLibrary = "libOpenImageDenoise.so.2";
constexpr int kDeviceTypeCpu = 1; // OIDN_DEVICE_TYPE_CPU
constexpr int kFormatFloat3 = 3;  // OIDN_FORMAT_FLOAT3

} // namespace

struct Denoiser::Api {
    using Handle = void*;
    Handle (*newDevice)(int type);
    void (*commitDevice)(Handle device);
    int (*getDeviceInt)(Handle device, const char* name);
    int (*getDeviceError)(Handle device, const char** message);
    void (*releaseDevice)(Handle device);
    Handle (*newFilter)(Handle device, const char* type);
    void (*setSharedFilterImage)(Handle filter, const char* name, void* ptr, int format, size_t width,
                                 size_t height, size_t byteOffset, size_t pixelByteStride,
                                 size_t rowByteStride);
    void (*setFilterBool)(Handle filter, const char* name, bool value);
    void (*setFilterInt)(Handle filter, const char* name, int value);
    void (*commitFilter)(Handle filter);
    void (*executeFilter)(Handle filter);
    void (*releaseFilter)(Handle filter);
};

/// The filter of the last image size, kept with its buffers: committing a filter sets up its
/// network (weights, scratch memory), which costs more than filtering one probe, and the images
/// of one bake all have one size. Shared images are read at execution, so only the pixels change.
struct Denoiser::Filter {
    void* handle = nullptr;
    int width = 0, height = 0;
    bool aux = false;
    DenoiseQuality quality = DenoiseQuality::High;
    std::vector<float> color, albedo, normal, output;
    std::mutex lock; // one filter at a time: OIDN's CPU device already uses every core
};

std::filesystem::path denoiserLibraryPath() {
    std::error_code ec;
    if (const char* p = std::getenv("PROBEPLACE_OIDN"); p && *p) {
        const std::filesystem::path given = p;
        return std::filesystem::is_directory(given, ec) ? given / kLibrary : given;
    }
    const std::filesystem::path exe = executableDir();
    const std::filesystem::path build = exe / "oidn" / "pyoidn" / "oidn" / "lib" / kLibrary;
    const std::filesystem::path installed =
        exe.parent_path() / "lib" / "probeplace" / "oidn" / "lib" / kLibrary;
    return std::filesystem::exists(build, ec) || !std::filesystem::exists(installed, ec) ? build : installed;
}

std::string denoiserInstallHint() {
    return "run scripts/setup, which installs Intel Open Image Denoise from the pyoidn wheel into "
           "build/oidn/, or name the library (or its folder) in PROBEPLACE_OIDN";
}

const Denoiser* Denoiser::load(const std::filesystem::path& path, std::string* why) {
    // Never unloaded: OIDN's device modules and TBB keep threads until exit.
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
        *why = path.string() + ": cannot load Intel Open Image Denoise (" + dlerror() + ")";
        return nullptr;
    }
    auto api = std::make_unique<Api>();
    bool missing = false;
    std::string missingName;
    auto bind = [&](auto& fn, const char* name) {
        fn = reinterpret_cast<std::remove_reference_t<decltype(fn)>>(dlsym(handle, name));
        if (!fn && !missing) missing = true, missingName = name;
    };
    bind(api->newDevice, "oidnNewDevice");
    bind(api->commitDevice, "oidnCommitDevice");
    bind(api->getDeviceInt, "oidnGetDeviceInt");
    bind(api->getDeviceError, "oidnGetDeviceError");
    bind(api->releaseDevice, "oidnReleaseDevice");
    bind(api->newFilter, "oidnNewFilter");
    bind(api->setSharedFilterImage, "oidnSetSharedFilterImage");
    bind(api->setFilterBool, "oidnSetFilterBool");
    bind(api->setFilterInt, "oidnSetFilterInt");
    bind(api->commitFilter, "oidnCommitFilter");
    bind(api->executeFilter, "oidnExecuteFilter");
    bind(api->releaseFilter, "oidnReleaseFilter");
    if (missing) {
        *why = path.string() + ": not Open Image Denoise 2 (no " + missingName + ")";
        return nullptr;
    }
    void* device = api->newDevice(kDeviceTypeCpu);
    const char* message = nullptr;
    if (device) api->commitDevice(device);
    if (!device || api->getDeviceError(device, &message) != 0) {
        *why = path.string() + ": Open Image Denoise has no CPU device (" +
               (message ? message : "oidnNewDevice failed") + ")";
        return nullptr;
    }
    const int version = api->getDeviceInt(device, "version"); // e.g. 20501
    std::unique_ptr<Denoiser> d(new Denoiser);
    d->device_ = device;
    d->name_ = "Open Image Denoise " + std::to_string(version / 10000) + "." +
               std::to_string(version / 100 % 100) + "." + std::to_string(version % 100);
    d->path_ = path;
    d->api_ = api.release();
    d->filter_ = new Filter;
    return d.release();
}

const Denoiser* Denoiser::get(std::string* why) {
    static std::string error;
    static const Denoiser* loaded = [] {
        const std::filesystem::path path = denoiserLibraryPath();
        std::error_code ec;
        if (!std::filesystem::exists(path, ec)) {
            error = path.string() + ": no Intel Open Image Denoise library there";
            return static_cast<const Denoiser*>(nullptr);
        }
        return load(path, &error);
    }();
    if (!loaded && why) *why = error;
    return loaded;
}

Denoiser::~Denoiser() {
    if (filter_ && filter_->handle) api_->releaseFilter(filter_->handle);
    delete filter_;
    if (api_ && device_) api_->releaseDevice(device_);
    delete api_;
}

void Denoiser::denoise(PlanarImage& color, const PlanarImage* albedo, const PlanarImage* normal, int wrap,
                       DenoiseQuality quality) const {
    const int W = color.width, H = color.height;
    for (const PlanarImage* aux : {albedo, normal})
        if (aux && (aux->width != W || aux->height != H))
            throw std::invalid_argument("Denoiser::denoise: auxiliary image of another size");
    if (W <= 0 || H <= 0) return;
    const bool aux = albedo && normal; // OIDN takes a normal only beside an albedo
    wrap = std::clamp(wrap, 0, W);
    const int P = W + 2 * wrap;
    const size_t plane = size_t(W) * H;
    Filter& f = *filter_;
    std::lock_guard<std::mutex> guard(f.lock);

    // Step 1: the filter for this size, made once.
    if (!f.handle || f.width != P || f.height != H || f.aux != aux || f.quality != quality) {
        if (f.handle) api_->releaseFilter(f.handle);
        f.width = P, f.height = H, f.aux = aux, f.quality = quality;
        for (auto* v : {&f.color, &f.albedo, &f.normal, &f.output})
            v->assign(size_t(P) * H * 3, 0.0f);
        f.handle = api_->newFilter(device_, "RT");
        auto image = [&](const char* name, std::vector<float>& v) {
            api_->setSharedFilterImage(f.handle, name, v.data(), kFormatFloat3, size_t(P), size_t(H), 0, 0,
                                       0);
        };
        image("color", f.color);
        if (aux) image("albedo", f.albedo), image("normal", f.normal);
        image("output", f.output);
        api_->setFilterBool(f.handle, "hdr", true);
        api_->setFilterBool(f.handle, "cleanAux", aux); // noise-free: the first hit, averaged
        api_->setFilterInt(f.handle, "quality", int(quality));
        api_->commitFilter(f.handle);
    }

    // Step 2: interleave with `wrap` columns of the other side on each edge (the equirect is
    // periodic in φ), and filter.
    auto interleave = [&](const PlanarImage& img, std::vector<float>& v) {
        for (int j = 0; j < H; ++j)
            for (int i = 0; i < P; ++i) {
                const int src = ((i - wrap) % W + W) % W;
                for (int c = 0; c < 3; ++c)
                    v[(size_t(j) * P + i) * 3 + c] = img.pixels[c * plane + size_t(j) * W + src];
            }
    };
    interleave(color, f.color);
    if (aux) interleave(*albedo, f.albedo), interleave(*normal, f.normal);
    api_->executeFilter(f.handle);
    const char* message = nullptr;
    if (api_->getDeviceError(device_, &message) != 0) {
        api_->releaseFilter(f.handle);
        f.handle = nullptr;
        throw std::runtime_error(std::string("Open Image Denoise: ") + (message ? message : "filter failed"));
    }

    // Step 3: back to planar, without the wrapped columns. The output is non-negative in HDR
    // mode; a pixel that is not finite would be OIDN's bug, so the input's stays there.
    for (int j = 0; j < H; ++j)
        for (int i = 0; i < W; ++i)
            for (int c = 0; c < 3; ++c) {
                const float v = f.output[(size_t(j) * P + i + wrap) * 3 + c];
                float& dst = color.pixels[c * plane + size_t(j) * W + i];
                if (std::isfinite(v)) dst = std::max(v, 0.0f);
            }
}

} // namespace pp
