// See bake.hpp.
#include "output/bake.hpp"

#include <algorithm>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string_view>
#include <system_error>

#include <xxhash.h>

#include "core/atomic_file.hpp"
#include "core/hash.hpp"

namespace pp {
namespace {

uint64_t positionHash(glm::vec3 p) {
    return fnv1a(std::string_view(reinterpret_cast<const char*>(&p), sizeof p));
}

constexpr size_t kSumBytes = sizeof(XXH64_hash_t);

// Streams the first `bytes` bytes of in through XXH3-64 (and into out, when given).
bool hashStream(std::istream& in, uint64_t bytes, std::ostream* out, XXH64_hash_t& sum) {
    std::unique_ptr<XXH3_state_t, decltype(&XXH3_freeState)> state(XXH3_createState(), XXH3_freeState);
    if (!state || XXH3_64bits_reset(state.get()) != XXH_OK) return false;
    std::vector<char> block(size_t(1) << 20);
    while (bytes > 0) {
        const size_t n = size_t(std::min<uint64_t>(bytes, block.size()));
        if (!in.read(block.data(), std::streamsize(n))) return false;
        XXH3_64bits_update(state.get(), block.data(), n);
        if (out && !out->write(block.data(), std::streamsize(n))) return false;
        bytes -= n;
    }
    sum = XXH3_64bits_digest(state.get());
    return true;
}

// Checks a cache file (and copies its EXR to out, when given); false with why when it fails.
bool readBake(const std::filesystem::path& cached, std::ostream* out, std::string& why) {
    std::error_code ec;
    const uintmax_t size = std::filesystem::file_size(cached, ec);
    if (ec) return why = "", false;
    if (size <= kSumBytes) return why = "shorter than its checksum", false;
    std::ifstream in(cached, std::ios::binary);
    XXH64_hash_t sum = 0, stored = 0;
    if (!in || !hashStream(in, size - kSumBytes, out, sum) ||
        !in.read(reinterpret_cast<char*>(&stored), kSumBytes))
        return why = "cannot be read", false;
    if (sum != stored) return why = "checksum mismatch", false;
    return true;
}

} // namespace

std::filesystem::path bakeCacheFile(const std::filesystem::path& cacheFolder, const std::string& sceneName,
                                    glm::vec3 p, int width, int height) {
    const uint64_t named =
        fnv1a(sceneName + "|renderer " + std::to_string(RendererRevision) + "|" PROBEPLACE_VERSION,
              positionHash(p));
    // ".exr.sum": an EXR with the checksum after it (earlier versions kept bare ".exr" files).
    return cacheFolder / "bake" /
           (std::to_string(width) + "x" + std::to_string(height) + "-" + hex16(named) + ".exr.sum");
}

bool bakeCacheSound(const std::filesystem::path& cached, std::string* why) {
    std::string w;
    const bool ok = readBake(cached, nullptr, w);
    if (why) *why = w;
    return ok;
}

void storeBake(const std::filesystem::path& exr, const std::filesystem::path& cached) {
    AtomicFile file(cached);
    {
        std::error_code ec;
        const uintmax_t size = std::filesystem::file_size(exr, ec);
        std::ifstream in(exr, std::ios::binary);
        std::ofstream out(file.temporary(), std::ios::binary);
        XXH64_hash_t sum = 0;
        if (ec || !in || !out || !hashStream(in, size, &out, sum) ||
            !out.write(reinterpret_cast<const char*>(&sum), kSumBytes) || !out.flush())
            throw std::runtime_error(cached.string() + ": cannot write " + exr.string());
    }
    file.commit();
}

void restoreBake(const std::filesystem::path& cached, const std::filesystem::path& target) {
    AtomicFile file(target);
    std::string why;
    {
        std::ofstream out(file.temporary(), std::ios::binary);
        if (!readBake(cached, &out, why) || !out.flush())
            throw std::runtime_error(target.string() + ": cannot copy the baked probe of the cache, " +
                                     cached.string() + (why.empty() ? "" : ": " + why));
    }
    file.commit();
}

std::vector<BakedProbe> bakeProbes(const ProbeRenderer& renderer, const RenderOptions& options,
                                   const std::vector<glm::vec3>& positions, const std::string& sceneName,
                                   const std::filesystem::path& cacheFolder, size_t& fromCache,
                                   std::vector<Skipped>& skipped) {
    std::vector<BakedProbe> baked;
    fromCache = 0;
    for (const glm::vec3 p : positions) {
        BakedProbe b;
        if (!cacheFolder.empty()) {
            const std::filesystem::path file =
                bakeCacheFile(cacheFolder, sceneName, p, options.width, options.height);
            b.cached = file.string();
            // A hit is a whole file under its checksum (written atomically); a damaged one is
            // baked again, and the output writer then replaces it.
            std::string why;
            if (bakeCacheSound(file, &why)) {
                ++fromCache;
                baked.push_back(std::move(b));
                continue;
            }
            if (!why.empty())
                skipped.push_back(
                    {"bake cache file", file.filename().string() + ": " + why + "; baked again"});
        }
        const uint64_t h = positionHash(p);
        b.image = renderer.renderOne(p, uint64_t(1) << 40 | (h & ((uint64_t(1) << 40) - 1)), options);
        baked.push_back(std::move(b));
    }
    return baked;
}

} // namespace pp
