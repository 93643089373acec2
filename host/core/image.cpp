// EXR and friends through OpenImageIO; see image.hpp.
#include "core/image.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <system_error>

#include <OpenImageIO/imageio.h>

#include "core/atomic_file.hpp"
#include "core/errors.hpp"

namespace pp {

size_t countNonFinite(const float* values, size_t n) {
    // On the bits, so that the compiler vectorises it: the exponent all ones is NaN or Inf.
    // This runs over every rendered pixel, so it must cost far less than the features.
    size_t bad = 0;
    for (size_t k = 0; k < n; ++k) {
        uint32_t bits;
        std::memcpy(&bits, values + k, 4);
        bad += (bits & 0x7f800000u) == 0x7f800000u;
    }
    return bad;
}

PlanarImage readImage(const std::filesystem::path& file, size_t* clamped) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec))
        throw InputError(file.string() + ": no such image file");
    auto in = OIIO::ImageInput::open(file.string());
    if (!in) throw InputError(file.string() + ": cannot read image: " + OIIO::geterror());
    const OIIO::ImageSpec& spec = in->spec();
    if (spec.width <= 0 || spec.height <= 0 || spec.nchannels < 1)
        throw InputError(file.string() + ": image has no pixels");
    const int w = spec.width, h = spec.height, nc = spec.nchannels;
    std::vector<float> interleaved(size_t(w) * h * nc);
    if (!in->read_image(0, 0, 0, nc, OIIO::TypeDesc::FLOAT, interleaved.data()))
        throw InputError(file.string() + ": corrupt image: " + in->geterror());
    in->close();

    PlanarImage img{w, h, std::vector<float>(size_t(3) * w * h)};
    size_t badPixels = 0, negatives = 0;
    for (size_t p = 0; p < size_t(w) * h; ++p) {
        bool bad = false;
        for (int c = 0; c < 3; ++c) {
            float v = interleaved[p * nc + std::min(c, nc - 1)];
            if (!std::isfinite(v)) bad = true;
            if (v < 0.0f) {
                v = 0.0f;
                ++negatives;
            }
            img.pixels[size_t(c) * w * h + p] = v;
        }
        badPixels += bad;
    }
    if (badPixels)
        throw InputError(file.string() + ": " + std::to_string(badPixels) +
                         " pixel(s) hold NaN or Inf; expected finite radiance everywhere");
    if (clamped) *clamped = negatives;
    return img;
}

void writeProbeExr(const std::filesystem::path& file, const PlanarImage& image,
                   const std::map<std::string, std::string>& attributes) {
    const int w = image.width, h = image.height;
    std::vector<float> interleaved(size_t(w) * h * 3);
    for (size_t p = 0; p < size_t(w) * h; ++p)
        for (int c = 0; c < 3; ++c) interleaved[p * 3 + c] = image.pixels[size_t(c) * w * h + p];

    OIIO::ImageSpec spec(w, h, 3, OIIO::TypeDesc::FLOAT);
    spec.attribute("compression", "zip");
    spec.attribute("probeplace:mapping",
                   "equirect; row j from the top, column i: theta = pi*(j+0.5)/H from +Y, "
                   "phi = 2*pi*(i+0.5)/W, d = (sin theta cos phi, cos theta, sin theta sin phi); "
                   "linear radiance W/(sr m^2)");
    for (const auto& [k, v] : attributes) spec.attribute("probeplace:" + k, v);

    AtomicFile out(file);
    auto o = OIIO::ImageOutput::create(out.temporary().string());
    if (!o || !o->open(out.temporary().string(), spec))
        throw std::runtime_error(file.string() + ": cannot write EXR: " + OIIO::geterror());
    if (!o->write_image(OIIO::TypeDesc::FLOAT, interleaved.data()))
        throw std::runtime_error(file.string() + ": cannot write EXR: " + o->geterror());
    o->close();
    out.commit();
}

} // namespace pp
