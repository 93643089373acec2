// Option parsing shared by the subcommands.
#pragma once
#include <cstdio>
#include <string>

#include <glm/glm.hpp>

#include "core/errors.hpp"
#include "core/hash.hpp"

namespace pp::cli {

/// "WxH" with positive integers; allowZero also takes "0x0" (meaning: none).
inline glm::ivec2 parseResolution(const std::string& s, const std::string& option, bool allowZero = false) {
    int w = 0, h = 0;
    char tail = 0;
    const bool ok = std::sscanf(s.c_str(), "%dx%d%c", &w, &h, &tail) == 2 && w <= 16384 && h <= 8192 &&
                    ((w > 0 && h > 0) || (allowZero && w == 0 && h == 0));
    if (!ok) throw InputError(option + " '" + s + "': expected WxH with positive integers, e.g. 128x64");
    return {w, h};
}

/// FNV-1a of a text, as 16 hex digits: the scene hash of probes.json.
inline std::string textHash(const std::string& text) {
    return hex16(fnv1a(text));
}

} // namespace pp::cli
