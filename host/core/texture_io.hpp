// Texture images through the image I/O module (image_module.hpp): headers read
// before any pixel is decoded, 8-bit writing for the level generator, and an
// RAII owner of one OpenImageIO TextureSystem for the renderer's lookups.
#pragma once
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace pp {

struct ImageHeader {
    int width = 0, height = 0, channels = 0;
    bool floatData = false; ///< half/float samples: linear, and may hold NaN
    std::string colorSpace; ///< OpenImageIO's guess ("sRGB", "Linear", ...), may be empty
};

/// The header of a file (bytes null) or of encoded bytes whose format `name`'s extension names.
/// Throws std::runtime_error with OpenImageIO's reason when it cannot be opened.
ImageHeader readImageHeader(const std::string& name, const std::vector<unsigned char>* bytes);

/// Every sample as float, interleaved, rows from the top. Throws std::runtime_error.
std::vector<float> readImageSamples(const std::string& name, const std::vector<unsigned char>* bytes);

/// Writes 8-bit samples (0..255), interleaved, in the format of the file's extension (PNG).
/// Throws std::runtime_error.
void writeImage8(const std::string& file, int width, int height, int channels,
                 const std::vector<float>& samples);

/// One OpenImageIO TextureSystem (mip-mapped, cached, thread-safe lookups) and its textures.
class TextureLookup {
  public:
    TextureLookup();
    ~TextureLookup();
    TextureLookup(const TextureLookup&) = delete;
    TextureLookup& operator=(const TextureLookup&) = delete;

    /// Registers a file (bytes null) or encoded bytes, which must outlive this; returns its id.
    /// Throws std::runtime_error when OpenImageIO cannot open it.
    int add(const std::string& name, const std::vector<unsigned char>* bytes);
    /// Bilinear RGBA at uv ((0,0) the top-left corner); wrap 0 repeat, 1 clamp, 2 mirror.
    glm::vec4 sample(int id, glm::vec2 uv, int wrapS, int wrapT) const;

  private:
    void* system_ = nullptr;
    std::vector<void*> textures_;
};

} // namespace pp
