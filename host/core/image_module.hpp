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
inline constexpr int kModuleVersion = 1;

struct Pixels {
    int width = 0, height = 0, channels = 0;
    std::vector<float> interleaved;             ///< width * height * channels, rows from the top
    std::map<std::string, std::string> strings; ///< the file's string attributes
};

struct Module {
    int version;
    /// Reads every channel of the first subimage as float; false with *error on failure.
    bool (*read)(const std::string& file, Pixels* out, std::string* error);
    /// Writes an interleaved RGB float EXR (zip, level 1) with the string attributes; false on failure.
    bool (*writeExr)(const std::string& file, const Pixels& in, std::string* error);
};

} // namespace pp::imageio

/// The module's one exported symbol.
extern "C" const pp::imageio::Module* probeplace_imageio_module();
