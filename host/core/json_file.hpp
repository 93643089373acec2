// Reading a JSON input file with messages that name it (exit code 2 on failure).
#pragma once
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "core/errors.hpp"

namespace pp {

/// Parses file; expected says what the file should be ("a probes.json of probeplace place").
inline nlohmann::json readJsonFile(const std::filesystem::path& file, const std::string& expected) {
    std::ifstream f(file, std::ios::binary);
    if (!f)
        throw InputError(file.string() + ": cannot open (" + std::strerror(errno) + "); expected " +
                         expected);
    try {
        return nlohmann::json::parse(f);
    } catch (const nlohmann::json::exception& e) {
        // parse_error, and out_of_range for a number beyond double (1e309).
        throw InputError(file.string() + ": not valid JSON (" + e.what() + "); expected " + expected);
    }
}

} // namespace pp
