// Texture images through the image I/O module; see texture_io.hpp.
#include "core/texture_io.hpp"

#include <stdexcept>

#include "core/image_module.hpp"

namespace pp {

ImageHeader readImageHeader(const std::string& name, const std::vector<unsigned char>* bytes) {
    imageio::Header h;
    std::string error;
    if (!imageModule().readHeader(name, bytes, &h, &error)) throw std::runtime_error(error);
    return {h.width, h.height, h.channels, h.floatData, h.colorSpace};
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

TextureLookup::TextureLookup() : system_(imageModule().texturesCreate()) {}

TextureLookup::~TextureLookup() {
    if (system_) imageModule().texturesDestroy(system_);
}

int TextureLookup::add(const std::string& name, const std::vector<unsigned char>* bytes) {
    std::string error;
    void* t = imageModule().texturesAdd(system_, name, bytes, &error);
    if (!t) throw std::runtime_error(error);
    textures_.push_back(t);
    return int(textures_.size() - 1);
}

glm::vec4 TextureLookup::sample(int id, glm::vec2 uv, int wrapS, int wrapT) const {
    glm::vec4 v;
    imageModule().texturesLookup(system_, textures_[size_t(id)], uv.x, uv.y, wrapS, wrapT, &v.x);
    return v;
}

} // namespace pp
