// The image I/O module: OpenImageIO behind the interface of image_module.hpp. Built as
// libprobeplace_imageio.so and loaded on first use (see image_module.hpp for why).
#include <algorithm>

#include <OpenImageIO/imageio.h>

#include "core/bounds.hpp"
#include "core/image_module.hpp"

namespace {

using pp::imageio::Pixels;

bool readPixels(const std::string& file, Pixels* out, std::string* error) {
    auto in = OIIO::ImageInput::open(file);
    if (!in) {
        *error = OIIO::geterror();
        return false;
    }
    const OIIO::ImageSpec& spec = in->spec();
    out->width = spec.width;
    out->height = spec.height;
    // Only RGB is ever used (alpha and extra layers are dropped), so only up to three channels
    // are read: a header's 64 channels would multiply the allocation for nothing.
    out->channels = std::min(spec.nchannels, 3);
    if (spec.width <= 0 || spec.height <= 0 || spec.nchannels < 1) return true; // caller reports
    // The header is checked before any pixel is allocated: a damaged or hostile file may claim
    // 100000x100000, which would end in bad_alloc or the OOM killer rather than a message.
    if (spec.width > pp::kMaxImageSide || spec.height > pp::kMaxImageSide ||
        size_t(spec.width) * size_t(spec.height) > pp::kMaxImagePixels ||
        spec.nchannels > pp::kMaxImageChannels || spec.depth > 1) {
        *error = "its header declares " + std::to_string(spec.width) + "x" + std::to_string(spec.height) +
                 "x" + std::to_string(spec.depth) + " pixels of " + std::to_string(spec.nchannels) +
                 " channels; expected at most " + std::to_string(pp::kMaxImageSide) + " per side, " +
                 std::to_string(pp::kMaxImagePixels) + " pixels and " +
                 std::to_string(pp::kMaxImageChannels) + " channels, one layer deep";
        return false;
    }
    out->interleaved.assign(size_t(spec.width) * spec.height * out->channels, 0.0f);
    if (!in->read_image(0, 0, 0, out->channels, OIIO::TypeDesc::FLOAT, out->interleaved.data())) {
        *error = in->geterror();
        return false;
    }
    for (const OIIO::ParamValue& p : spec.extra_attribs)
        if (p.type() == OIIO::TypeDesc::STRING) out->strings[p.name().string()] = p.get_string();
    in->close();
    return true;
}

bool writeExr(const std::string& file, const Pixels& px, std::string* error) {
    OIIO::ImageSpec spec(px.width, px.height, px.channels, OIIO::TypeDesc::FLOAT);
    spec.attribute("compression",
                   "zip:1"); // level 1: a third faster than the default, 1 % larger on path-traced probes
    for (const auto& [k, v] : px.strings)
        spec.attribute(k, v);
    auto o = OIIO::ImageOutput::create(file);
    if (!o || !o->open(file, spec)) {
        *error = OIIO::geterror();
        return false;
    }
    if (!o->write_image(OIIO::TypeDesc::FLOAT, px.interleaved.data())) {
        *error = o->geterror();
        return false;
    }
    return o->close();
}

const pp::imageio::Module kModule{pp::imageio::kModuleVersion, readPixels, writeExr};

} // namespace

extern "C" __attribute__((visibility("default"))) const pp::imageio::Module* probeplace_imageio_module() {
    return &kModule;
}
