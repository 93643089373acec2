// What a file's name says about it.
#pragma once
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <string>

namespace pp {

/// The extension of a file's name in lower case, with its dot: ".exr" for "probe.EXR", "" for none.
inline std::string lowerExtension(const std::filesystem::path& file) {
    std::string ext = file.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    return ext;
}

} // namespace pp
