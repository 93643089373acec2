// The interface between image.cpp and the image I/O module (image_oiio_module.cpp).
//
// OpenImageIO links about 260 shared libraries (ffmpeg, GDAL, HDF5, GStreamer, ...); resolving
// their symbols costs a fifth of a second at every process start, which is most of a cached
// re-run. So OpenImageIO lives in a module, libprobeplace_imageio.so beside the executable,
// that image.cpp loads with dlopen() the first time a program reads or writes an image.
// Both sides are built by this project with the same compiler, so C++ types cross the line.
#pragma once
#include <map>
#include <string>
#include <vector>

namespace pp::imageio {

/// Bumped whenever this struct changes, so that a stale module is refused, not misused.
inline constexpr int kModuleVersion = 3;

struct Pixels {
    int width = 0, height = 0, channels = 0;
    std::vector<float> interleaved;             ///< width * height * channels, rows from the top
    std::map<std::string, std::string> strings; ///< the file's string attributes
};

/// An image's header: what is known before any pixel is decoded.
struct Header {
    int width = 0, height = 0, channels = 0;
    bool floatData = false; ///< half or float samples (EXR, HDR): linear, may hold NaN
    std::string colorSpace; ///< OpenImageIO's "oiio:ColorSpace" guess ("sRGB", "Linear", ...)
    int bits = 8;           ///< bits per sample of the file's format
};

/// Encoded bytes in memory, or null for a file on disk.
using Bytes = const std::vector<unsigned char>*;

struct Module {
    int version;
    /// Reads every channel of the first subimage as float; false with *error on failure.
    bool (*read)(const std::string& file, Pixels* out, std::string* error);
    /// Writes an interleaved RGB float EXR (zip, level 1) with the string attributes; false on failure.
    bool (*writeExr)(const std::string& file, const Pixels& in, std::string* error);
    /// Reads the header of a file (bytes null) or of encoded bytes named `name` (whose extension
    /// picks the format); false with *error when it cannot be opened.
    bool (*readHeader)(const std::string& name, Bytes bytes, Header* out, std::string* error);
    /// Reads every channel as float from a file or from bytes; false with *error on failure.
    bool (*readAny)(const std::string& name, Bytes bytes, Pixels* out, std::string* error);
    /// Writes interleaved 8-bit samples (px values 0..255 in floats), the format from the extension.
    bool (*write8)(const std::string& file, const Pixels& in, std::string* error);

    // A TextureSystem (mip-mapped, cached, thread-safe), opaque to the caller.
    void* (*texturesCreate)();
    void (*texturesDestroy)(void* system);
    /// Registers a texture (bytes, when given, must outlive the system); null with *error on failure.
    void* (*texturesAdd)(void* system, const std::string& name, Bytes bytes, std::string* error);
    /// A lookup at (s, t), t down from the top row; wrap 0 repeat, 1 clamp, 2 mirror. width 0:
    /// bilinear on the finest level; width > 0: a footprint that wide in s and t, trilinear.
    /// rgba: grey is replicated, a missing alpha is 1.
    void (*texturesLookup)(void* system, void* texture, float s, float t, float width, int wrapS, int wrapT,
                           float* rgba);
    /// A texture (file, or bytes) as float RGBA, grey replicated and a missing alpha 1, and its
    /// mip levels made by OpenImageIO, finest first, each side halved (at least 1) down to 1x1;
    /// the header is checked against the size bound first. False with *error on failure.
    bool (*readMipChain)(const std::string& name, Bytes bytes, std::vector<Pixels>* levels,
                         std::string* error);
};

} // namespace pp::imageio

namespace pp {
/// The module, loaded on the first call (image.cpp); throws std::runtime_error when it cannot be.
const imageio::Module& imageModule();
} // namespace pp

/// The module's one exported symbol.
extern "C" const pp::imageio::Module* probeplace_imageio_module();
