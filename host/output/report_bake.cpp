// See report_bake.hpp.
#include "output/report_bake.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <system_error>

#include "core/image.hpp"
#include "core/parallel.hpp"
#include "output/report.hpp"

namespace pp::report {
namespace {

constexpr int kPictureWidth = 128; // 128x64: a row of the table, not a viewer

std::string escaped(const std::string& s) {
    std::string o;
    for (char ch : s)
        o += ch == '&'   ? "&amp;"
             : ch == '<' ? "&lt;"
             : ch == '>' ? "&gt;"
             : ch == '"' ? "&quot;"
                         : std::string(1, ch);
    return o;
}

float luminance(float r, float g, float b) {
    return 0.2126f * r + 0.7152f * g + 0.0722f * b;
}

unsigned char srgb8(float linear) {
    const float v = std::clamp(linear, 0.0f, 1.0f);
    const float s = v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
    return static_cast<unsigned char>(std::lround(s * 255.0f));
}

} // namespace

std::string bakedPictureName(size_t k) {
    char b[40];
    std::snprintf(b, sizeof b, "report/probe-%03zu.png", k);
    return b;
}

std::string bakedCell(const PlacementResult& r, size_t k) {
    if (k >= r.baked.size()) return "–";
    const std::string exr = escaped(bakedName(k));
    const BakedProbe& b = r.baked[k];
    const bool picture = b.image.width > 0 || !b.cached.empty();
    return "<a href=\"" + exr + "\">" +
           (picture ? "<img src=\"" + escaped(bakedPictureName(k)) + "\" width=\"" +
                          std::to_string(kPictureWidth) + "\" height=\"" + std::to_string(kPictureWidth / 2) +
                          "\" alt=\"probe " + std::to_string(k) + ", tone-mapped\"><br>"
                    : std::string()) +
           exr + "</a>";
}

std::vector<std::vector<unsigned char>> toneMapped(const std::vector<const PlanarImage*>& images,
                                                   int pictureWidth, int& width, int& height) {
    // Step 1: box-reduce each image to the picture's size (whole blocks of source pixels).
    std::vector<PlanarImage> small;
    width = height = 0;
    for (const PlanarImage* img : images) {
        const int f = std::max(1, img->width / std::max(1, pictureWidth));
        const int w = std::max(1, img->width / f), h = std::max(1, img->height / f);
        PlanarImage s{w, h, std::vector<float>(size_t(3) * w * h, 0.0f)};
        for (int c = 0; c < 3; ++c)
            for (int j = 0; j < h; ++j)
                for (int i = 0; i < w; ++i) {
                    double sum = 0;
                    int n = 0;
                    for (int y = j * f; y < std::min(img->height, (j + 1) * f); ++y)
                        for (int x = i * f; x < std::min(img->width, (i + 1) * f); ++x, ++n)
                            sum += img->plane(c)[size_t(y) * img->width + x];
                    s.plane(c)[size_t(j) * w + i] = n ? float(sum / n) : 0.0f;
                }
        width = std::max(width, w);
        height = std::max(height, h);
        small.push_back(std::move(s));
    }
    // Step 2: one exposure, from the log-average luminance of all pictures (Reinhard's key 0.18).
    double logSum = 0;
    size_t n = 0;
    for (const PlanarImage& s : small)
        for (size_t p = 0; p < size_t(s.width) * s.height; ++p) {
            const float y = luminance(s.plane(0)[p], s.plane(1)[p], s.plane(2)[p]);
            if (std::isfinite(y)) logSum += std::log(1e-6 + std::max(0.0f, y)), ++n;
        }
    const float exposure = n ? float(0.18 / std::exp(logSum / double(n))) : 1.0f;
    // Step 3: Reinhard on luminance (hue kept), then sRGB.
    std::vector<std::vector<unsigned char>> out;
    for (const PlanarImage& s : small) {
        std::vector<unsigned char> rgb(size_t(3) * width * height, 0);
        for (int j = 0; j < s.height; ++j)
            for (int i = 0; i < s.width; ++i) {
                const size_t p = size_t(j) * s.width + i;
                float c[3] = {s.plane(0)[p] * exposure, s.plane(1)[p] * exposure, s.plane(2)[p] * exposure};
                const float y = luminance(c[0], c[1], c[2]);
                const float scale = y > 0 && std::isfinite(y) ? 1.0f / (1.0f + y) : 0.0f;
                for (int k = 0; k < 3; ++k)
                    rgb[(size_t(j) * width + i) * 3 + k] = srgb8(c[k] * scale);
            }
        out.push_back(std::move(rgb));
    }
    return out;
}

void writeBakedPictures(const std::filesystem::path& dir, const PlacementResult& r) {
    std::vector<PlanarImage> read(r.baked.size());
    std::vector<const PlanarImage*> images;
    std::vector<size_t> which;
    for (size_t k = 0; k < r.baked.size(); ++k) {
        const BakedProbe& b = r.baked[k];
        if (b.image.width > 0) {
            images.push_back(&b.image);
        } else {
            std::error_code ec;
            const std::filesystem::path exr = dir / bakedName(k);
            if (b.cached.empty() || !std::filesystem::exists(exr, ec)) continue;
            read[k] = readImage(exr);
            images.push_back(&read[k]);
        }
        which.push_back(k);
    }
    if (images.empty()) return;
    int w = 0, h = 0;
    const std::vector<std::vector<unsigned char>> pictures = toneMapped(images, kPictureWidth, w, h);
    std::filesystem::create_directories(dir / "report");
    parallelFor(pictures.size(), 0, [&](size_t begin, size_t end) {
        for (size_t i = begin; i < end; ++i)
            writeRgb8(dir / bakedPictureName(which[i]), w, h, pictures[i]);
    });
}

} // namespace pp::report
