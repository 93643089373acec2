// The image I/O module: OpenImageIO behind the interface of image_module.hpp. Built as
// libprobeplace_imageio.so and loaded on first use (see image_module.hpp for why).
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imagecache.h>
#include <OpenImageIO/imageio.h>
#include <OpenImageIO/texture.h>

#include <algorithm>
#include <memory>
#include <mutex>

#include "core/bounds.hpp"
#include "core/image_module.hpp"

namespace {

using pp::imageio::Pixels;

/// The header is checked before any pixel is allocated: a damaged or hostile file may claim
/// 100000x100000, which would end in bad_alloc or the OOM killer rather than a message.
bool tooLarge(const OIIO::ImageSpec& spec, std::string* error) {
    if (spec.width <= pp::kMaxImageSide && spec.height <= pp::kMaxImageSide &&
        size_t(spec.width) * size_t(spec.height) <= pp::kMaxImagePixels &&
        spec.nchannels <= pp::kMaxImageChannels && spec.depth <= 1)
        return false;
    *error = "its header declares " + std::to_string(spec.width) + "x" + std::to_string(spec.height) + "x" +
             std::to_string(spec.depth) + " pixels of " + std::to_string(spec.nchannels) +
             " channels; expected at most " + std::to_string(pp::kMaxImageSide) + " per side, " +
             std::to_string(pp::kMaxImagePixels) + " pixels and " + std::to_string(pp::kMaxImageChannels) +
             " channels, one layer deep";
    return true;
}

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
    if (tooLarge(spec, error)) return false;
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

/// An open image: a file, or bytes through an IOProxy that reads memory (kept alive with it).
struct OpenImage {
    std::unique_ptr<OIIO::Filesystem::IOMemReader> proxy;
    std::unique_ptr<OIIO::ImageInput> in;
};

/// Opens name (or bytes); false, with OIIO's message, when it cannot.
bool openImage(const std::string& name, pp::imageio::Bytes bytes, OpenImage& image, std::string* error) {
    if (bytes) {
        image.proxy = std::make_unique<OIIO::Filesystem::IOMemReader>(bytes->data(), bytes->size());
        image.in = OIIO::ImageInput::open(name, nullptr, image.proxy.get());
    } else {
        image.in = OIIO::ImageInput::open(name);
    }
    if (!image.in) *error = OIIO::geterror();
    return bool(image.in);
}

/// openImage, then its size copied into out (a Header or Pixels).
template <class Sized>
bool openSized(const std::string& name, pp::imageio::Bytes bytes, OpenImage& image, Sized* out,
               std::string* error) {
    if (!openImage(name, bytes, image, error)) return false;
    const OIIO::ImageSpec& spec = image.in->spec();
    out->width = spec.width;
    out->height = spec.height;
    out->channels = spec.nchannels;
    return true;
}

bool readHeader(const std::string& name, pp::imageio::Bytes bytes, pp::imageio::Header* out,
                std::string* error) {
    OpenImage image;
    if (!openSized(name, bytes, image, out, error)) return false;
    const OIIO::ImageSpec& spec = image.in->spec();
    out->floatData = spec.format.basetype == OIIO::TypeDesc::FLOAT ||
                     spec.format.basetype == OIIO::TypeDesc::HALF ||
                     spec.format.basetype == OIIO::TypeDesc::DOUBLE;
    out->colorSpace = spec.get_string_attribute("oiio:ColorSpace");
    out->bits = int(spec.format.size() * 8);
    return true;
}

bool readAny(const std::string& name, pp::imageio::Bytes bytes, Pixels* out, std::string* error) {
    if (!bytes) return readPixels(name, out, error);
    OpenImage image;
    if (!openSized(name, bytes, image, out, error)) return false;
    const OIIO::ImageSpec& spec = image.in->spec();
    if (spec.width <= 0 || spec.height <= 0 || spec.nchannels < 1) return true; // caller reports
    if (tooLarge(spec, error)) return false;
    out->interleaved.assign(size_t(spec.width) * spec.height * spec.nchannels, 0.0f);
    if (!image.in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, out->interleaved.data())) {
        *error = image.in->geterror();
        return false;
    }
    return true;
}

bool write8(const std::string& file, const Pixels& px, std::string* error) {
    OIIO::ImageSpec spec(px.width, px.height, px.channels, OIIO::TypeDesc::UINT8);
    std::vector<unsigned char> bytes(px.interleaved.size());
    for (size_t k = 0; k < bytes.size(); ++k)
        bytes[k] = (unsigned char)(std::min(255.0f, std::max(0.0f, px.interleaved[k] + 0.5f)));
    auto o = OIIO::ImageOutput::create(file);
    if (!o || !o->open(file, spec)) {
        *error = OIIO::geterror();
        return false;
    }
    if (!o->write_image(OIIO::TypeDesc::UINT8, bytes.data())) {
        *error = o->geterror();
        return false;
    }
    return o->close();
}

/// A texture as float RGBA (grey replicated, a missing alpha 1) and its mip levels, each made by
/// OpenImageIO from the one before (ImageBufAlgo::resize with a box filter one destination
/// pixel wide: a 2x2 mean where the sides halve evenly), finest first, down to 1x1.
bool readMipChain(const std::string& name, pp::imageio::Bytes bytes, std::vector<Pixels>* levels,
                  std::string* error) {
    OpenImage image;
    if (!openImage(name, bytes, image, error)) return false;
    const auto& in = image.in;
    const OIIO::ImageSpec& spec = in->spec();
    if (spec.width <= 0 || spec.height <= 0 || spec.nchannels < 1) {
        *error = "it has no pixels";
        return false;
    }
    if (tooLarge(spec, error)) return false;
    const int nc = std::min(spec.nchannels, 4);
    std::vector<float> raw(size_t(spec.width) * spec.height * nc);
    if (!in->read_image(0, 0, 0, nc, OIIO::TypeDesc::FLOAT, raw.data())) {
        *error = in->geterror();
        return false;
    }
    in->close();
    Pixels base{spec.width, spec.height, 4, std::vector<float>(size_t(spec.width) * spec.height * 4), {}};
    for (size_t k = 0; k < size_t(spec.width) * spec.height; ++k) {
        const float* v = &raw[k * nc];
        float* o = &base.interleaved[k * 4];
        o[0] = v[0];
        o[1] = nc >= 3 ? v[1] : v[0];
        o[2] = nc >= 3 ? v[2] : v[0];
        o[3] = nc == 2 ? v[1] : nc == 4 ? v[3] : 1.0f;
    }
    levels->clear();
    levels->push_back(std::move(base));
    while (levels->back().width > 1 || levels->back().height > 1) {
        Pixels& fine = levels->back();
        OIIO::ImageBuf src(OIIO::ImageSpec(fine.width, fine.height, 4, OIIO::TypeDesc::FLOAT),
                           fine.interleaved.data());
        const int w = std::max(1, fine.width / 2), h = std::max(1, fine.height / 2);
        OIIO::ImageBuf dst(OIIO::ImageSpec(w, h, 4, OIIO::TypeDesc::FLOAT));
        if (!OIIO::ImageBufAlgo::resize(dst, src, "box", 1.0f)) {
            *error = "cannot make its mip levels: " + dst.geterror();
            return false;
        }
        Pixels coarse{w, h, 4, std::vector<float>(size_t(w) * h * 4), {}};
        if (!dst.get_pixels(OIIO::ROI(0, w, 0, h, 0, 1, 0, 4), OIIO::TypeDesc::FLOAT,
                            coarse.interleaved.data())) {
            *error = "cannot make its mip levels: " + dst.geterror();
            return false;
        }
        levels->push_back(std::move(coarse));
    }
    return true;
}

/// A TextureSystem of its own (not OpenImageIO's shared one) and the memory readers of its
/// embedded textures, which the cache may reopen at any time.
struct Textures {
    OIIO::TextureSystem* ts = nullptr;
    std::mutex mutex;
    std::vector<std::unique_ptr<OIIO::Filesystem::IOMemReader>> proxies;
    struct Entry {
        OIIO::TextureSystem::TextureHandle* handle;
        int channels;
    };
    std::vector<std::unique_ptr<Entry>> entries;
};

void* texturesCreate() {
    auto* t = new Textures;
    t->ts = OIIO::TextureSystem::create(false);
    // Untiled PNGs and JPEGs are tiled in memory, so that lookups stay cheap.
    t->ts->attribute("autotile", 64);
    return t;
}

void texturesDestroy(void* system) {
    auto* t = static_cast<Textures*>(system);
    OIIO::TextureSystem::destroy(t->ts);
    delete t;
}

void* texturesAdd(void* system, const std::string& name, pp::imageio::Bytes bytes, std::string* error) {
    auto* t = static_cast<Textures*>(system);
    std::lock_guard<std::mutex> lock(t->mutex);
    const OIIO::ustring uname(name);
    if (bytes) {
        t->proxies.push_back(std::make_unique<OIIO::Filesystem::IOMemReader>(bytes->data(), bytes->size()));
        OIIO::ImageSpec config;
        void* proxy = t->proxies.back().get();
        config.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxy);
        if (!t->ts->imagecache()->add_file(uname, nullptr, &config)) {
            *error = t->ts->geterror();
            return nullptr;
        }
    }
    auto* handle = t->ts->get_texture_handle(uname);
    int channels = 0;
    if (!handle ||
        !t->ts->get_texture_info(uname, 0, OIIO::ustring("channels"), OIIO::TypeDesc::INT, &channels) ||
        channels < 1) {
        *error = t->ts->geterror();
        if (error->empty()) *error = "cannot open it as a texture";
        return nullptr;
    }
    t->entries.push_back(std::make_unique<Textures::Entry>(Textures::Entry{handle, channels}));
    return t->entries.back().get();
}

void texturesLookup(void* system, void* texture, float s, float t, float width, int wrapS, int wrapT,
                    float* rgba) {
    auto* ts = static_cast<Textures*>(system)->ts;
    const auto* e = static_cast<const Textures::Entry*>(texture);
    // The per-thread record, looked up once per thread and system rather than on every call.
    thread_local OIIO::TextureSystem* cachedSystem = nullptr;
    thread_local OIIO::TextureSystem::Perthread* perthread = nullptr;
    if (cachedSystem != ts) {
        cachedSystem = ts;
        perthread = ts->get_perthread_info();
    }
    static const OIIO::TextureOpt::Wrap wraps[3] = {
        OIIO::TextureOpt::WrapPeriodic, OIIO::TextureOpt::WrapClamp, OIIO::TextureOpt::WrapMirror};
    OIIO::TextureOpt opt;
    opt.swrap = wraps[wrapS < 0 || wrapS > 2 ? 0 : wrapS];
    opt.twrap = wraps[wrapT < 0 || wrapT > 2 ? 0 : wrapT];
    opt.interpmode = OIIO::TextureOpt::InterpBilinear;
    // No footprint: the finest level, bilinear. A footprint of `width` (in s and t alike): trilinear
    // between the two levels it falls between, OpenImageIO's own level selection.
    opt.mipmode = width > 0.0f ? OIIO::TextureOpt::MipModeTrilinear : OIIO::TextureOpt::MipModeNoMIP;
    const int nc = std::min(e->channels, 4);
    float v[4] = {0.0f, 0.0f, 0.0f, 1.0f};
    if (!ts->texture(e->handle, perthread, opt, s, t, width, 0, 0, width, nc, v)) v[0] = v[1] = v[2] = 0.0f;
    if (nc <= 2) { // grey, or grey and alpha
        rgba[3] = nc == 2 ? v[1] : 1.0f;
        rgba[0] = rgba[1] = rgba[2] = v[0];
        return;
    }
    for (int c = 0; c < 4; ++c)
        rgba[c] = c < nc ? v[c] : 1.0f;
}

const pp::imageio::Module kModule{pp::imageio::kModuleVersion,
                                  readPixels,
                                  writeExr,
                                  readHeader,
                                  readAny,
                                  write8,
                                  texturesCreate,
                                  texturesDestroy,
                                  texturesAdd,
                                  texturesLookup,
                                  readMipChain};

} // namespace

extern "C" __attribute__((visibility("default"))) const pp::imageio::Module* probeplace_imageio_module() {
    return &kModule;
}
