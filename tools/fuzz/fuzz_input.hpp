// What the fuzz targets share: the bytes of one input as a file (the parsers under test read
// files), and the rule that an input may only ever end in InputError (exit 2). Anything else
// that escapes a target (another exception type: exit 1) aborts, so both libFuzzer and the
// mutation loop (mutate_main.cpp) report it as a crash with the input that caused it.
#pragma once
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include "core/errors.hpp"

namespace pp::fuzz {

/// A folder of this process's own, removed at exit.
inline const std::filesystem::path& workDir() {
    static const std::filesystem::path dir = [] {
        auto d = std::filesystem::temp_directory_path() / ("probeplace-fuzz-" + std::to_string(::getpid()));
        std::filesystem::create_directories(d);
        std::atexit([] {
            std::error_code ec;
            std::filesystem::remove_all(workDir(), ec);
        });
        return d;
    }();
    return dir;
}

/// Writes the input to workDir()/name and returns its path.
inline std::filesystem::path asFile(const uint8_t* data, size_t size, const std::string& name) {
    const auto p = workDir() / name;
    std::filesystem::create_directories(p.parent_path());
    std::ofstream(p, std::ios::binary | std::ios::trunc)
        .write(reinterpret_cast<const char*>(data), std::streamsize(size));
    return p;
}

/// Runs body; InputError is the expected answer to bad input, anything else is a finding.
template <class F> int expectInputErrorOnly(F&& body) {
    try {
        body();
    } catch (const InputError&) {
    } catch (const std::exception& e) {
        std::fprintf(stderr, "fuzz: not an InputError (would exit 1): %s\n", e.what());
        std::abort();
    }
    return 0;
}

} // namespace pp::fuzz
