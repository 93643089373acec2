// EXR and friends through OpenImageIO, which lives in a module loaded on first use; see
// image.hpp and image_module.hpp.
#include "core/image.hpp"

#include <zlib.h>

#include <dlfcn.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <system_error>

#include "core/atomic_file.hpp"
#include "core/bounds.hpp"
#include "core/data_dir.hpp"
#include "core/errors.hpp"
#include "core/image_module.hpp"

namespace pp {

namespace {

// Beside the executable (the build tree), else in the install's lib/probeplace/.
std::filesystem::path modulePath() {
    if (const char* p = std::getenv("PROBEPLACE_IMAGEIO_MODULE"); p && *p) return p;
    const std::filesystem::path exe = executableDir();
    const std::filesystem::path beside = exe / "libprobeplace_imageio.so";
    const std::filesystem::path installed =
        exe.parent_path() / "lib" / "probeplace" / "libprobeplace_imageio.so";
    std::error_code ec;
    return std::filesystem::exists(beside, ec) || !std::filesystem::exists(installed, ec) ? beside
                                                                                          : installed;
}

/// OpenEXR sizes its chunk tables from the header's dataWindow while it opens a file, before
/// the module can look at the size: 562 bytes declaring a large window took 1.8 GB and 3.5 s
/// to be refused (found by fuzz_exr). So the window is read here first, from the header's
/// attributes (name, type, size, value; an empty name ends the header), and held to the image
/// bounds of core/bounds.hpp. A header this cannot follow is left to OpenEXR to refuse.
void checkExrWindow(const std::filesystem::path& file) {
    std::ifstream in(file, std::ios::binary);
    char head[8];
    if (!in.read(head, 8) || std::memcmp(head, "\x76\x2f\x31\x01", 4) != 0) return;
    auto readName = [&](std::string& out) {
        out.clear();
        for (char ch; in.get(ch);) {
            if (ch == 0) return true;
            if (out.size() >= 255) return false;
            out += ch;
        }
        return false;
    };
    for (int attrs = 0; attrs < 1024; ++attrs) {
        std::string name, type;
        if (!readName(name) || name.empty() || !readName(type)) return;
        int32_t size = 0;
        if (!in.read(reinterpret_cast<char*>(&size), 4) || size < 0) return;
        if (name != "dataWindow" || type != "box2i" || size != 16) {
            in.seekg(size, std::ios::cur);
            continue;
        }
        int32_t box[4];
        if (!in.read(reinterpret_cast<char*>(box), 16)) return;
        const int64_t w = int64_t(box[2]) - box[0] + 1, h = int64_t(box[3]) - box[1] + 1;
        if (w > 0 && h > 0 && w <= kMaxImageSide && h <= kMaxImageSide && uint64_t(w * h) <= kMaxImagePixels)
            return;
        throw InputError(file.string() + ": cannot read image: its EXR header declares a data window of " +
                         std::to_string(w) + "x" + std::to_string(h) + " pixels; expected at most " +
                         std::to_string(kMaxImageSide) + " per side and " + std::to_string(kMaxImagePixels) +
                         " pixels");
    }
}

} // namespace

const imageio::Module& imageModule() {
    // Loaded once, never unloaded: OpenImageIO keeps global state until exit.
    static const imageio::Module* module = [] {
        const std::filesystem::path path = modulePath();
        void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
        if (!handle)
            throw std::runtime_error(path.string() + ": cannot load the image I/O module (" + dlerror() +
                                     "); it is built beside the probeplace binary, or name it in "
                                     "PROBEPLACE_IMAGEIO_MODULE");
        using Entry = const imageio::Module* (*)();
        auto entry = reinterpret_cast<Entry>(dlsym(handle, "probeplace_imageio_module"));
        const imageio::Module* m = entry ? entry() : nullptr;
        if (!m || m->version != imageio::kModuleVersion)
            throw std::runtime_error(path.string() + ": not an image I/O module of this build of probeplace "
                                                     "(rebuild it)");
        return m;
    }();
    return *module;
}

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

PlanarImage readImage(const std::filesystem::path& file, size_t* clamped,
                      std::map<std::string, std::string>* attributes) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec)) throw InputError(file.string() + ": no such image file");
    checkExrWindow(file);
    imageio::Pixels px;
    std::string error;
    if (!imageModule().read(file.string(), &px, &error))
        throw InputError(file.string() + ": cannot read image: " + error);
    if (px.width <= 0 || px.height <= 0 || px.channels < 1)
        throw InputError(file.string() + ": image has no pixels");
    const int w = px.width, h = px.height, nc = px.channels;
    const std::vector<float>& interleaved = px.interleaved;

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
    if (attributes) *attributes = std::move(px.strings);
    return img;
}

void writeProbeExr(const std::filesystem::path& file, const PlanarImage& image,
                   const std::map<std::string, std::string>& attributes) {
    const int w = image.width, h = image.height;
    imageio::Pixels px{w, h, 3, std::vector<float>(size_t(w) * h * 3), {}};
    for (size_t p = 0; p < size_t(w) * h; ++p)
        for (int c = 0; c < 3; ++c)
            px.interleaved[p * 3 + c] = image.pixels[size_t(c) * w * h + p];
    px.strings["probeplace:mapping"] =
        "equirect; row j from the top, column i: theta = pi*(j+0.5)/H from +Y, "
        "phi = 2*pi*(i+0.5)/W, d = (sin theta cos phi, cos theta, sin theta sin phi); "
        "linear radiance W/(sr m^2)";
    for (const auto& [k, v] : attributes)
        px.strings["probeplace:" + k] = v;

    AtomicFile out(file);
    std::string error;
    if (!imageModule().writeExr(out.temporary().string(), px, &error))
        throw std::runtime_error(file.string() + ": cannot write EXR: " + error);
    out.commit();
}

void writeRgb8(const std::filesystem::path& file, int width, int height,
               const std::vector<unsigned char>& rgb) {
    if (width <= 0 || height <= 0 || rgb.size() != size_t(width) * height * 3)
        throw std::runtime_error(file.string() + ": cannot write image: expected " + std::to_string(width) +
                                 "x" + std::to_string(height) + " RGB bytes");
    // PNG written here on zlib rather than through the OpenImageIO module: loading that module
    // costs most of a second, which a cached run that writes no EXR would pay for its pictures.
    // Filter "Sub" (each byte minus the one a pixel to its left) turns the report's flat colours into
    // runs of zeros, which zlib's run-length strategy packs at several times the speed of deflate.
    std::string raw(size_t(height) * (1 + size_t(width) * 3), '\0');
    for (int y = 0; y < height; ++y) {
        const unsigned char* row = rgb.data() + size_t(y) * width * 3;
        char* out = raw.data() + size_t(y) * (1 + size_t(width) * 3);
        out[0] = 1;
        for (size_t i = 0; i < size_t(width) * 3; ++i)
            out[1 + i] = char(i < 3 ? row[i] : uint8_t(row[i] - row[i - 3]));
    }
    z_stream z{};
    if (deflateInit2(&z, 6, Z_DEFLATED, 15, 8, Z_RLE) != Z_OK)
        throw std::runtime_error(file.string() + ": cannot write image: zlib failed");
    std::string idat(deflateBound(&z, uLong(raw.size())), '\0');
    z.next_in = reinterpret_cast<Bytef*>(raw.data());
    z.avail_in = uInt(raw.size());
    z.next_out = reinterpret_cast<Bytef*>(idat.data());
    z.avail_out = uInt(idat.size());
    const int done = deflate(&z, Z_FINISH);
    const uLong packed = z.total_out;
    deflateEnd(&z);
    if (done != Z_STREAM_END) throw std::runtime_error(file.string() + ": cannot write image: zlib failed");
    idat.resize(packed);
    std::string png("\x89PNG\r\n\x1a\n", 8);
    const auto be32 = [](std::string& o, uint32_t v) {
        for (int s = 24; s >= 0; s -= 8)
            o += char((v >> s) & 0xff);
    };
    const auto chunk = [&](const char* type, const std::string& data) {
        be32(png, uint32_t(data.size()));
        const std::string body = std::string(type, 4) + data;
        png += body;
        be32(png, uint32_t(crc32(0, reinterpret_cast<const Bytef*>(body.data()), uInt(body.size()))));
    };
    std::string ihdr;
    be32(ihdr, uint32_t(width));
    be32(ihdr, uint32_t(height));
    ihdr += std::string("\x08\x02\x00\x00\x00", 5); // 8 bits, RGB, deflate, filter method 0, no interlace
    chunk("IHDR", ihdr);
    chunk("IDAT", idat);
    chunk("IEND", "");
    writeFileAtomic(file, png);
}

} // namespace pp
