// The image I/O module: OpenImageIO behind the interface of image_module.hpp. Built as
// libprobeplace_imageio.so and loaded on first use (see image_module.hpp for why).
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imagecache.h>
#include <OpenImageIO/imageio.h>
#include <OpenImageIO/texture.h>

#include <algorithm>
#include <memory>
#include <mutex>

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
    out->channels = spec.nchannels;
    if (spec.width <= 0 || spec.height <= 0 || spec.nchannels < 1) return true; // caller reports
    out->interleaved.assign(size_t(spec.width) * spec.height * spec.nchannels, 0.0f);
    if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, out->interleaved.data())) {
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

/// Opens a file, or bytes through an IOProxy that reads memory.
std::unique_ptr<OIIO::ImageInput> openAny(const std::string& name, pp::imageio::Bytes bytes,
                                          std::unique_ptr<OIIO::Filesystem::IOMemReader>& proxy) {
    if (!bytes) return OIIO::ImageInput::open(name);
    proxy = std::make_unique<OIIO::Filesystem::IOMemReader>(bytes->data(), bytes->size());
    return OIIO::ImageInput::open(name, nullptr, proxy.get());
}

bool readHeader(const std::string& name, pp::imageio::Bytes bytes, pp::imageio::Header* out,
                std::string* error) {
    std::unique_ptr<OIIO::Filesystem::IOMemReader> proxy;
    auto in = openAny(name, bytes, proxy);
    if (!in) {
        *error = OIIO::geterror();
        return false;
    }
    const OIIO::ImageSpec& spec = in->spec();
    out->width = spec.width;
    out->height = spec.height;
    out->channels = spec.nchannels;
    out->floatData = spec.format.basetype == OIIO::TypeDesc::FLOAT ||
                     spec.format.basetype == OIIO::TypeDesc::HALF ||
                     spec.format.basetype == OIIO::TypeDesc::DOUBLE;
    out->colorSpace = spec.get_string_attribute("oiio:ColorSpace");
    return true;
}

bool readAny(const std::string& name, pp::imageio::Bytes bytes, Pixels* out, std::string* error) {
    if (!bytes) return readPixels(name, out, error);
    std::unique_ptr<OIIO::Filesystem::IOMemReader> proxy;
    auto in = openAny(name, bytes, proxy);
    if (!in) {
        *error = OIIO::geterror();
        return false;
    }
    const OIIO::ImageSpec& spec = in->spec();
    out->width = spec.width;
    out->height = spec.height;
    out->channels = spec.nchannels;
    if (spec.width <= 0 || spec.height <= 0 || spec.nchannels < 1) return true; // caller reports
    out->interleaved.assign(size_t(spec.width) * spec.height * spec.nchannels, 0.0f);
    if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, out->interleaved.data())) {
        *error = in->geterror();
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
    // Untiled PNGs and JPEGs are tiled and mip-mapped in memory, so that lookups stay cheap.
    t->ts->attribute("automip", 1);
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

void texturesLookup(void* system, void* texture, float s, float t, int wrapS, int wrapT, float* rgba) {
    auto* ts = static_cast<Textures*>(system)->ts;
    const auto* e = static_cast<const Textures::Entry*>(texture);
    static const OIIO::TextureOpt::Wrap wraps[3] = {
        OIIO::TextureOpt::WrapPeriodic, OIIO::TextureOpt::WrapClamp, OIIO::TextureOpt::WrapMirror};
    OIIO::TextureOpt opt;
    opt.swrap = wraps[wrapS < 0 || wrapS > 2 ? 0 : wrapS];
    opt.twrap = wraps[wrapT < 0 || wrapT > 2 ? 0 : wrapT];
    opt.interpmode = OIIO::TextureOpt::InterpBilinear;
    const int nc = std::min(e->channels, 4);
    float v[4] = {0.0f, 0.0f, 0.0f, 1.0f};
    if (!ts->texture(e->handle, ts->get_perthread_info(), opt, s, t, 0, 0, 0, 0, nc, v))
        v[0] = v[1] = v[2] = 0.0f;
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
                                  texturesLookup};

} // namespace

extern "C" __attribute__((visibility("default"))) const pp::imageio::Module* probeplace_imageio_module() {
    return &kModule;
}
