// Texture images through the image I/O module (image_module.hpp): headers read
// before any pixel is decoded, 8-bit writing for the level generator, the renderer's textures
// (mip levels made by OpenImageIO, held in memory) and an RAII owner of an OpenImageIO
// TextureSystem.
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace pp {

namespace imageio {
struct Pixels;
}

struct ImageHeader {
    int width = 0, height = 0, channels = 0;
    bool floatData = false; ///< half/float samples: linear, and may hold NaN
    std::string colorSpace; ///< OpenImageIO's guess ("sRGB", "Linear", ...), may be empty
    int bits = 8;           ///< bits per sample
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

/// OpenImageIO's TextureSystem (mip-mapped, cached, thread-safe) and its textures: what
/// TextureLookup falls back to for textures past its memory budget, and the reference the tests
/// compare TextureLookup's filtering against.
class TextureSystemLookup {
  public:
    TextureSystemLookup();
    ~TextureSystemLookup();
    TextureSystemLookup(const TextureSystemLookup&) = delete;
    TextureSystemLookup& operator=(const TextureSystemLookup&) = delete;

    /// Registers a file (bytes null) or encoded bytes, which must outlive this; returns its id.
    /// Throws std::runtime_error when OpenImageIO cannot open it.
    int add(const std::string& name, const std::vector<unsigned char>* bytes);
    /// RGBA at uv ((0,0) the top-left corner); wrap 0 repeat, 1 clamp, 2 mirror. width 0: bilinear
    /// on the finest level; width > 0: a footprint that wide in uv, trilinear (OpenImageIO's levels).
    glm::vec4 sample(int id, glm::vec2 uv, float width, int wrapS, int wrapT) const;

  private:
    void* system_ = nullptr;
    std::vector<void*> textures_;
};

/// The renderer's textures: each one's mip levels in memory (8-bit RGBA, or float RGBA for
/// files with wider samples), decoded and filtered by OpenImageIO once at load (readMipChain),
/// and looked up here without a call through the image module: a TextureSystem lookup costs
/// about a microsecond, as much as a ray, these 5-10x less (docs/renderer.md#textures).
/// Textures past a memory budget of kInMemoryBytes go through a TextureSystem instead (bounded
/// by its cache). Thread-safe lookups.
class TextureLookup {
  public:
    /// Bytes of mip levels held in memory before textures go through the TextureSystem.
    static constexpr size_t kInMemoryBytes = size_t(1) << 30;

    TextureLookup();
    ~TextureLookup();
    TextureLookup(const TextureLookup&) = delete;
    TextureLookup& operator=(const TextureLookup&) = delete;

    /// Registers a file (bytes null) or encoded bytes, which must outlive this; returns its id.
    /// Throws std::runtime_error when OpenImageIO cannot read it.
    int add(const std::string& name, const std::vector<unsigned char>* bytes);
    /// RGBA at uv ((0,0) the top-left corner, texel centres at (i + 0.5) / size); wrap 0 repeat,
    /// 1 clamp, 2 mirror (OpenImageIO's conventions). width: the footprint in uv (0: none); the
    /// level is log2(width x the longer side), trilinear between the two around it, the finest
    /// level bilinear where it is below 0.
    /// blend false: the nearest level alone, bilinear (half the fetches, for lookups whose
    /// detail is averaged away anyway).
    glm::vec4 sample(int id, glm::vec2 uv, float width, int wrapS, int wrapT, bool blend = true) const;
    /// True when every texel of texture id is the same: sample() then returns it without a fetch.
    bool uniform(int id) const { return textures_[size_t(id)].uniform; }
    /// Mip levels of texture id held in memory (0 when it goes through the TextureSystem).
    size_t levels(int id) const { return textures_[size_t(id)].levels.size(); }
    /// Bytes of mip levels held in memory, all textures.
    size_t memoryBytes() const { return bytes_; }

  private:
    /// One mip level, rows from the top: 8-bit RGBA where the file has 8-bit samples (a texel in
    /// 4 bytes, so that more of a level stays in the cache), float RGBA otherwise.
    struct Level {
        int width = 0, height = 0;
        std::vector<uint32_t> bytes;   ///< 8-bit: R, G, B, A from the lowest byte
        std::vector<glm::vec4> floats; ///< otherwise
    };
    struct Entry {
        std::vector<Level> levels; ///< finest first; empty when it goes through system_
        bool uniform = false;
        glm::vec4 value{1.0f}; ///< the texel of a uniform texture
        int systemId = -1;     ///< id in system_, or -1
    };
    static glm::vec4 bilinear(const Level& level, float s, float t, int wrapS, int wrapT);
    static Level level(const imageio::Pixels& px, bool eightBit);

    std::vector<Entry> textures_;
    size_t bytes_ = 0;
    std::unique_ptr<TextureSystemLookup> system_; ///< made for the first texture past the budget
};

} // namespace pp
