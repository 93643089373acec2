// Intel Open Image Denoise, loaded at run time with dlopen(), as the image module is
// (image_module.hpp): the library comes from the `pyoidn` wheel that scripts/setup installs under
// build/ (or from PROBEPLACE_OIDN, or an install's lib/probeplace/oidn/lib/), and a run without it
// still works. Only the few C functions of OIDN's documented C API that the bake uses are
// declared (denoiser.cpp); no Python is involved at run time.
#pragma once
#include <filesystem>
#include <string>

#include "core/image.hpp"

namespace pp {

/// Where the library is looked for, in order: PROBEPLACE_OIDN (the library file, or a folder
/// that holds it), the build tree's wheel (<exe>/oidn/pyoidn/oidn/lib/), an install's
/// <exe>/../lib/probeplace/oidn/lib/.
std::filesystem::path denoiserLibraryPath();

/// How to get the library, for messages ("run scripts/setup, which installs ...").
std::string denoiserInstallHint();

/// OIDN's `quality` filter parameter (OIDN_QUALITY_FAST, _BALANCED, _HIGH: 4, 5, 6); High is the
/// library's default.
enum class DenoiseQuality { Fast = 4, Balanced = 5, High = 6 };

/// OIDN's RT filter on the CPU device: HDR colour with albedo and normal images of the first hit
/// (cleanAux: they are noise-free). Thread-safe: calls take turns on one filter.
class Denoiser {
  public:
    /// Loads the library at path; null with *why (the file and dlopen's or OIDN's message) when
    /// it cannot be loaded or its device does not start.
    static const Denoiser* load(const std::filesystem::path& path, std::string* why);
    /// The library of denoiserLibraryPath(), loaded on the first call; null with *why when absent.
    static const Denoiser* get(std::string* why);

    /// Denoises color in place. albedo and normal (same size; may be null) are the first hit's
    /// auxiliary images. The equirect wraps around in φ: the filter sees `wrap` columns of the
    /// other side on each edge, so the seam at φ = 0 is denoised like any other column. Throws
    /// std::runtime_error with OIDN's message when the filter fails.
    void denoise(PlanarImage& color, const PlanarImage* albedo, const PlanarImage* normal, int wrap = 16,
                 DenoiseQuality quality = DenoiseQuality::High) const;

    /// "Open Image Denoise 2.5.1": what probes.json records (no path, so that it compares
    /// between machines).
    const std::string& name() const { return name_; }
    /// "Open Image Denoise 2.5.1 (path)", for the summary.
    std::string description() const { return name_ + " (" + path_.string() + ")"; }

    struct Api;
    struct Filter;
    ~Denoiser();

  private:
    Denoiser() = default;
    const Api* api_ = nullptr;
    Filter* filter_ = nullptr; ///< kept between calls (denoiser.cpp says why)
    void* device_ = nullptr;
    std::string name_;
    std::filesystem::path path_;
};

} // namespace pp
