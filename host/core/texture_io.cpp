// Texture images through the image I/O module; see texture_io.hpp.
#include "core/texture_io.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "core/image_module.hpp"

namespace pp {

ImageHeader readImageHeader(const std::string& name, const std::vector<unsigned char>* bytes) {
    imageio::Header h;
    std::string error;
    if (!imageModule().readHeader(name, bytes, &h, &error)) throw std::runtime_error(error);
    return {h.width, h.height, h.channels, h.floatData, h.colorSpace, h.bits};
}

std::vector<float> readImageSamples(const std::string& name, const std::vector<unsigned char>* bytes) {
    imageio::Pixels px;
    std::string error;
    if (!imageModule().readAny(name, bytes, &px, &error)) throw std::runtime_error(error);
    return std::move(px.interleaved);
}

void writeImage8(const std::string& file, int width, int height, int channels,
                 const std::vector<float>& samples) {
    imageio::Pixels px{width, height, channels, samples, {}};
    std::string error;
    if (!imageModule().write8(file, px, &error))
        throw std::runtime_error(file + ": cannot write image: " + error);
}

TextureSystemLookup::TextureSystemLookup() : system_(imageModule().texturesCreate()) {}

TextureSystemLookup::~TextureSystemLookup() {
    if (system_) imageModule().texturesDestroy(system_);
}

int TextureSystemLookup::add(const std::string& name, const std::vector<unsigned char>* bytes) {
    std::string error;
    void* t = imageModule().texturesAdd(system_, name, bytes, &error);
    if (!t) throw std::runtime_error(error);
    textures_.push_back(t);
    return int(textures_.size() - 1);
}

glm::vec4 TextureSystemLookup::sample(int id, glm::vec2 uv, float width, int wrapS, int wrapT) const {
    glm::vec4 v;
    imageModule().texturesLookup(system_, textures_[size_t(id)], uv.x, uv.y, width, wrapS, wrapT, &v.x);
    return v;
}

TextureLookup::TextureLookup() = default;
TextureLookup::~TextureLookup() = default;

int TextureLookup::add(const std::string& name, const std::vector<unsigned char>* bytes) {
    Entry e;
    // The levels of a w x h texture take at most 4/3 of its texels.
    const ImageHeader h = readImageHeader(name, bytes);
    const bool eightBit = !h.floatData && h.bits <= 8;
    const size_t need = size_t(h.width) * size_t(h.height) * (eightBit ? 4 : sizeof(glm::vec4)) * 4 / 3;
    if (bytes_ + need > kInMemoryBytes) {
        if (!system_) system_ = std::make_unique<TextureSystemLookup>();
        e.systemId = system_->add(name, bytes);
        textures_.push_back(std::move(e));
        return int(textures_.size() - 1);
    }
    std::vector<imageio::Pixels> chain;
    std::string error;
    if (!imageModule().readMipChain(name, bytes, &chain, &error)) throw std::runtime_error(error);
    const std::vector<float>& finest = chain.front().interleaved;
    e.uniform = true;
    for (size_t k = 4; k < finest.size() && e.uniform; ++k)
        e.uniform = finest[k] == finest[k % 4];
    e.value = glm::vec4(finest[0], finest[1], finest[2], finest[3]);
    for (const imageio::Pixels& px : chain) {
        e.levels.push_back(level(px, eightBit));
        bytes_ += e.levels.back().bytes.size() * 4 + e.levels.back().floats.size() * sizeof(glm::vec4);
    }
    textures_.push_back(std::move(e));
    return int(textures_.size() - 1);
}

namespace {
/// Texel indices i and i + 1 wrapped into [0, n): OpenImageIO's periodic, clamp and mirror rules
/// (one division for both, none for a power-of-two side under periodic wrap).
inline void wrapPair(int i, int n, int mode, int& i0, int& i1) {
    if (mode == 1) {
        i0 = i < 0 ? 0 : i >= n ? n - 1 : i;
        i1 = i + 1 < 0 ? 0 : i + 1 >= n ? n - 1 : i + 1;
        return;
    }
    if (mode == 2) {
        auto mirror = [n](int k) {
            if (k < 0) k = -k - 1;
            const int period = k / n;
            k -= period * n;
            return period & 1 ? n - 1 - k : k;
        };
        i0 = mirror(i);
        i1 = mirror(i + 1);
        return;
    }
    if ((n & (n - 1)) == 0) {
        i0 = i & (n - 1);
    } else {
        i0 = i % n;
        if (i0 < 0) i0 += n;
    }
    i1 = i0 + 1 == n ? 0 : i0 + 1;
}

/// Floor of x as an int, x kept within a range where the wrap arithmetic cannot overflow.
inline int floorIndex(float x, float& frac) {
    x = std::isfinite(x) ? std::clamp(x, -1e9f, 1e9f) : 0.0f;
    const float f = std::floor(x);
    frac = x - f;
    return int(f);
}
} // namespace

TextureLookup::Level TextureLookup::level(const imageio::Pixels& px, bool eightBit) {
    Level l;
    l.width = px.width;
    l.height = px.height;
    const size_t n = size_t(px.width) * px.height;
    if (!eightBit) {
        l.floats.resize(n);
        std::memcpy(l.floats.data(), px.interleaved.data(), n * sizeof(glm::vec4));
        return l;
    }
    // The finest level holds the file's codes exactly; coarser levels round OpenImageIO's means.
    l.bytes.resize(n);
    for (size_t k = 0; k < n; ++k) {
        uint32_t v = 0;
        for (int c = 0; c < 4; ++c)
            v |= uint32_t(std::lround(std::clamp(px.interleaved[k * 4 + c], 0.0f, 1.0f) * 255.0f)) << (8 * c);
        l.bytes[k] = v;
    }
    return l;
}

namespace {
inline glm::vec4 unpack(uint32_t v) {
    return glm::vec4(float(v & 0xffu), float((v >> 8) & 0xffu), float((v >> 16) & 0xffu), float(v >> 24));
}
} // namespace

glm::vec4 TextureLookup::bilinear(const Level& l, float s, float t, int wrapS, int wrapT) {
    float a, b;
    const int i = floorIndex(s * float(l.width) - 0.5f, a), j = floorIndex(t * float(l.height) - 0.5f, b);
    int i0, i1, r0, r1;
    wrapPair(i, l.width, wrapS, i0, i1);
    wrapPair(j, l.height, wrapT, r0, r1);
    const size_t j0 = size_t(r0) * l.width, j1 = size_t(r1) * l.width;
    const float w00 = (1.0f - a) * (1.0f - b), w10 = a * (1.0f - b), w01 = (1.0f - a) * b, w11 = a * b;
    if (l.floats.empty()) {
        const uint32_t* p = l.bytes.data();
        return (w00 * unpack(p[j0 + i0]) + w10 * unpack(p[j0 + i1]) + w01 * unpack(p[j1 + i0]) +
                w11 * unpack(p[j1 + i1])) *
               (1.0f / 255.0f);
    }
    const glm::vec4* p = l.floats.data();
    return w00 * p[j0 + i0] + w10 * p[j0 + i1] + w01 * p[j1 + i0] + w11 * p[j1 + i1];
}

glm::vec4 TextureLookup::sample(int id, glm::vec2 uv, float width, int wrapS, int wrapT, bool blend) const {
    const Entry& e = textures_[size_t(id)];
    if (e.uniform) return e.value;
    if (e.systemId >= 0) return system_->sample(e.systemId, uv, width, wrapS, wrapT);
    // The level is log2 of the footprint in texels of the finest level; log2 is only taken where
    // the footprint falls between two levels.
    const Level& finest = e.levels.front();
    const float texels = width * float(std::max(finest.width, finest.height));
    const size_t top = e.levels.size() - 1;
    if (!(texels > 1.0f) || top == 0) return bilinear(finest, uv.x, uv.y, wrapS, wrapT);
    if (texels >= float(size_t(1) << std::min<size_t>(top, 30)))
        return bilinear(e.levels.back(), uv.x, uv.y, wrapS, wrapT);
    const float lod = std::log2(texels);
    if (!blend) return bilinear(e.levels[std::min(top, size_t(lod + 0.5f))], uv.x, uv.y, wrapS, wrapT);
    const size_t k = size_t(lod);
    const float f = lod - float(k);
    return (1.0f - f) * bilinear(e.levels[k], uv.x, uv.y, wrapS, wrapT) +
           f * bilinear(e.levels[k + 1], uv.x, uv.y, wrapS, wrapT);
}

} // namespace pp
