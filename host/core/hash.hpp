// FNV-1a, the one stable hash of the project: cache keys (features, bakes, kernel binaries)
// and the scene hash of probes.json. Stable across runs and machines, not cryptographic.
#pragma once
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

namespace pp {

constexpr uint64_t kFnvOffset = 1469598103934665603ull;

/// FNV-1a of bytes, continuing from h (kFnvOffset to start).
inline uint64_t fnv1a(std::string_view bytes, uint64_t h = kFnvOffset) {
    for (unsigned char c : bytes)
        h = (h ^ c) * 1099511628211ull;
    return h;
}

/// A hash as 16 hex digits.
inline std::string hex16(uint64_t h) {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", (unsigned long long)h);
    return buf;
}

} // namespace pp
