// HDR images in the planar layout the kernels read (R plane, G plane, B plane,
// rows from the top), and their EXR I/O through OpenImageIO (loaded on first use, see
// image_module.hpp).
#pragma once
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace pp {

/// A linear-radiance RGB image, planar: pixels[c * width * height + j * width + i].
struct PlanarImage {
    int width = 0, height = 0;
    std::vector<float> pixels;

    float* plane(int c) { return pixels.data() + size_t(c) * width * height; }
    const float* plane(int c) const { return pixels.data() + size_t(c) * width * height; }
};

/// Reads any image OpenImageIO reads (RGB or RGBA, any size; alpha is dropped, one channel is
/// grey). Throws InputError naming the file when it is missing, unreadable or holds NaN or Inf
/// (with the number of such pixels). Negative values are clamped to 0 and counted in *clamped;
/// the file's string attributes (EXR header, e.g. "probeplace:position") go to *attributes.
PlanarImage readImage(const std::filesystem::path& file, size_t* clamped = nullptr,
                      std::map<std::string, std::string>* attributes = nullptr);

/// Writes an equirect probe as a float RGB EXR, atomically (temporary name, then rename), with
/// the mapping of docs/design.md#conventions and any extra attributes in its metadata.
void writeProbeExr(const std::filesystem::path& file, const PlanarImage& image,
                   const std::map<std::string, std::string>& attributes = {});

/// Writes an 8-bit RGB picture (rows from the top, width * height * 3 bytes) as a PNG, atomically:
/// the report's pictures for bug reports and chat.
void writeRgb8(const std::filesystem::path& file, int width, int height,
               const std::vector<unsigned char>& rgb);

/// Number of NaN or Inf values in a float array.
size_t countNonFinite(const float* values, size_t n);

} // namespace pp
