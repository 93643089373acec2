// The preview's section of report.html; see report_preview.hpp.
#include "output/report_preview.hpp"

#include <cstdio>
#include <fstream>
#include <sstream>

#include "core/atomic_file.hpp"

namespace pp {

namespace {
constexpr const char* Begin = "<!-- probeplace preview: begin -->";
constexpr const char* End = "<!-- probeplace preview: end -->";

std::string num(double v, int digits) {
    char b[64];
    std::snprintf(b, sizeof b, "%.*f", digits, v);
    return b;
}

std::string esc(const std::string& s) {
    std::string o;
    for (char c : s)
        o += c == '<'   ? "&lt;"
             : c == '>' ? "&gt;"
             : c == '&' ? "&amp;"
             : c == '"' ? "&quot;"
                        : std::string(1, c);
    return o;
}

std::string img(const std::string& src, const std::string& caption) {
    return "<figure><img loading=\"lazy\" src=\"" + esc(src) + "\" alt=\"" + esc(caption) +
           "\"><figcaption>" + caption + "</figcaption></figure>";
}
} // namespace

std::string previewSection(const PreviewReport& r) {
    std::string o = std::string(Begin) + "\n<section id=\"player-views\"><h2>What a player sees</h2>\n";
    o += "<p>Every surface wears a GGX glossy coat (weight " + num(r.coat, 2) +
         ") over its own diffuse material. <em>Truth</em>: the coat reflects the scene, path traced. "
         "The probe images read the coat's reflection from the probes as the exported engines do "
         "(<code>box-fixed</code>: the probe's map prefiltered at the probe, read along the box-corrected "
         "mirror direction: Godot, Unity, EEVEE); the heat map is |ΔY| / mean Y of the truth over blocks of "
         "6×6 pixels, white at 100 %. "
         "The diffuse part is the same image in all, so they differ only in the reflection. " +
         std::to_string(r.view.width) + "×" + std::to_string(r.view.height) + ", " +
         std::to_string(r.view.spp) +
         " spp. The table gives the relative L2 of the reflection under both lobe models "
         "(<code>box</code>: the lobe integrated at the shaded point).</p>\n";
    o += "<style>#player-views figure{display:inline-block;margin:2px;font-size:12px}"
         "#player-views img{width:320px;height:auto;display:block}</style>\n";
    for (const PreviewView& v : r.views) {
        const auto& c = v.camera;
        o += "<h3>" + esc(c.label) + ": from (" + num(c.position.x, 2) + ", " + num(c.position.y, 2) + ", " +
             num(c.position.z, 2) + ") towards (" + num(c.target.x, 2) + ", " + num(c.target.y, 2) + ", " +
             num(c.target.z, 2) + ")</h3>\n";
        for (const PreviewImages& im : v.images) {
            o += "<div>" + img(im.truth, "truth, roughness " + num(im.roughness, 2));
            for (size_t k = 0; k < r.sets.size(); ++k) {
                const size_t m = size_t(LobeModel::BoxFixed);
                const ImageError& e = im.error[k][m];
                o += img(im.probes[k][m],
                         esc(r.sets[k]) + " (" + std::to_string(r.setSizes[k]) + " probes), box-fixed");
                o += img(im.heat[k][m],
                         "heat map, mean " + num(e.heatMean, 3) + "; L2 " + num(e.reflectionL2, 3));
            }
            o += "</div>\n<table><tr><th>roughness " + num(im.roughness, 2) + " (truth's noise " +
                 num(im.noiseFloor, 3) + ")</th>";
            for (LobeModel m : AllLobeModels)
                o += std::string("<th>") + lobeModelName(m) + ": L2 (heat mean)</th>";
            o += "</tr>";
            for (size_t k = 0; k < r.sets.size(); ++k) {
                o += "<tr><td>" + esc(r.sets[k]) + "</td>";
                for (LobeModel m : AllLobeModels) {
                    const ImageError& e = im.error[k][size_t(m)];
                    o += "<td>" + num(e.reflectionL2, 3) + " (" + num(e.heatMean, 3) + ")</td>";
                }
                o += "</tr>";
            }
            o += "</table>\n";
        }
    }
    return o + "</section>\n" + End + "\n";
}

std::string previewPage(const PreviewReport& r) {
    return "<!doctype html><html><head><meta charset=\"utf-8\"><title>" + esc(r.sceneName) +
           ": what a player sees</title></head><body>\n" + previewSection(r) + "</body></html>\n";
}

bool addPreviewToReport(const std::filesystem::path& report, const PreviewReport& r) {
    std::ifstream in(report, std::ios::binary);
    if (!in) return false;
    std::stringstream ss;
    ss << in.rdbuf();
    std::string page = ss.str();
    const std::string section = previewSection(r);
    const size_t b = page.find(Begin), e = page.find(End);
    if (b != std::string::npos && e != std::string::npos && e > b) {
        page.replace(b, e + std::string(End).size() + 1 - b, section);
    } else {
        const size_t body = page.rfind("</body>");
        page.insert(body == std::string::npos ? page.size() : body, section);
    }
    writeFileAtomic(report, page);
    return true;
}

} // namespace pp
