// Binary files of the feature cache; see feature_cache.hpp. Little-endian
// host layout, a magic and the key at the top of each file, the XXH3-64 of
// everything before it at the end.
#include "features/feature_cache.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#include <xxhash.h>

#include "core/atomic_file.hpp"

namespace pp {
namespace {

// Version 02 of the grid and 03 of the shards: the checksum at the end.
constexpr char kGridMagic[8] = {'P', 'P', 'G', 'R', 'I', 'D', '0', '2'};
// The maps sit on kMapAlign boundaries of the file (see writeShard).
constexpr char kShardMagic[8] = {'P', 'P', 'F', 'E', 'A', 'T', '0', '3'};
constexpr char kPlanMagic[8] = {'P', 'P', 'P', 'L', 'A', 'N', '0', '1'};
constexpr size_t kMapBytes = EvalFloats * sizeof(float); ///< one evaluation map
// 64 KiB: a multiple of the page size on every Linux target (4, 16 or 64 KiB pages).
constexpr uint64_t kMapAlign = 65536;
constexpr size_t kSumBytes = sizeof(XXH64_hash_t);
constexpr size_t kShardPoints = 4096; ///< the shards place writes

uint64_t alignUp(uint64_t v) {
    return (v + kMapAlign - 1) / kMapAlign * kMapAlign;
}

struct Writer {
    std::string bytes;
    template <class T> void put(const T& v) { bytes.append(reinterpret_cast<const char*>(&v), sizeof v); }
    template <class T> void putArray(const T* v, size_t n) {
        bytes.append(reinterpret_cast<const char*>(v), n * sizeof(T));
    }
    void putString(const std::string& s) {
        put(uint32_t(s.size()));
        bytes += s;
    }
    /// The checksum of everything so far, last.
    const std::string& sealed() {
        put(XXH64_hash_t(XXH3_64bits(bytes.data(), bytes.size())));
        return bytes;
    }
};

struct Reader {
    std::string bytes;
    size_t at = 0;
    bool ok = true;
    size_t left() const { return at <= bytes.size() ? bytes.size() - at : 0; }
    template <class T> T get() {
        T v{};
        if (sizeof v > left()) return ok = false, v;
        std::memcpy(&v, bytes.data() + at, sizeof v);
        at += sizeof v;
        return v;
    }
    template <class T> void getArray(T* v, size_t n) {
        if (n > left() / sizeof(T)) return void(ok = false);
        std::memcpy(v, bytes.data() + at, n * sizeof(T));
        at += n * sizeof(T);
    }
    std::string getString() {
        const uint32_t n = get<uint32_t>();
        if (!ok || n > left()) return ok = false, std::string();
        std::string s = bytes.substr(at, n);
        at += n;
        return s;
    }
};

// A whole small file (grid.bin, plan.bin) whose checksum holds, without its checksum.
bool readSealed(const std::filesystem::path& p, Reader& r, std::string& why) {
    std::error_code ec;
    const auto size = std::filesystem::file_size(p, ec);
    std::ifstream f(p, std::ios::binary);
    if (ec || !f) return why = "cannot be read", false;
    if (size < kSumBytes) return why = "shorter than its checksum", false;
    r.bytes.resize(size); // one read: a stream iterator costs more than the disk
    f.read(r.bytes.data(), std::streamsize(size));
    if (!f) return why = "cannot be read", false;
    XXH64_hash_t stored;
    std::memcpy(&stored, r.bytes.data() + size - kSumBytes, kSumBytes);
    r.bytes.resize(size - kSumBytes);
    if (XXH3_64bits(r.bytes.data(), r.bytes.size()) != stored) return why = "checksum mismatch", false;
    return true;
}

bool magicIs(Reader& r, const char (&magic)[8]) {
    char m[8];
    r.getArray(m, 8);
    return r.ok && std::memcmp(m, magic, 8) == 0;
}

bool allFinite(const float* v, size_t n) {
    for (size_t k = 0; k < n; ++k)
        if (!std::isfinite(v[k])) return false;
    return true;
}

std::string shardName(size_t begin, size_t end) {
    char name[64];
    std::snprintf(name, sizeof name, "shard-%08zu-%08zu.bin", begin, end);
    return name;
}

// "shard-B-E.bin" with decimal B and E (at least 8 digits each, as shardName writes them).
bool parseShardName(const std::string& name, size_t& begin, size_t& end) {
    unsigned long long b = 0, e = 0;
    int used = 0;
    if (std::sscanf(name.c_str(), "shard-%llu-%llu.bin%n", &b, &e, &used) != 2 || size_t(used) != name.size())
        return false;
    begin = size_t(b), end = size_t(e);
    return name == shardName(begin, end);
}

bool isTemporary(const std::string& name) {
    return name.size() > 1 && name[0] == '.' && name.find(".tmp") != std::string::npos;
}

struct Fd {
    int fd;
    explicit Fd(const std::filesystem::path& p) : fd(::open(p.c_str(), O_RDONLY | O_CLOEXEC)) {}
    ~Fd() {
        if (fd >= 0) ::close(fd);
    }
    Fd(const Fd&) = delete;
    Fd& operator=(const Fd&) = delete;
};

// One shard file, its header checked and its checksum verified. The file stays open from the
// check to the reads and the mapping, so what is used is what was checked.
struct Shard {
    std::string name;
    std::shared_ptr<Fd> file;
    size_t begin = 0, end = 0;
    uint64_t headerEnd = 0, rawOffset = 0, filteredOffset = 0;
};

// Reads n bytes at offset, all of them or false.
bool readAt(int fd, void* out, size_t n, uint64_t offset) {
    size_t got = 0;
    while (got < n) {
        const ssize_t k = ::pread(fd, static_cast<char*>(out) + got, n - got, off_t(offset + got));
        if (k <= 0) return false;
        got += size_t(k);
    }
    return true;
}

// Whether the last 8 bytes of a file of `size` bytes are the XXH3-64 of the others.
bool checksumHolds(int fd, uint64_t size) {
    if (size < kSumBytes) return false;
    std::unique_ptr<XXH3_state_t, decltype(&XXH3_freeState)> state(XXH3_createState(), XXH3_freeState);
    if (!state || XXH3_64bits_reset(state.get()) != XXH_OK) return false;
    std::vector<char> block(size_t(4) << 20);
    const uint64_t body = size - kSumBytes;
    for (uint64_t at = 0; at < body;) {
        const size_t n = size_t(std::min<uint64_t>(block.size(), body - at));
        if (!readAt(fd, block.data(), n, at)) return false;
        XXH3_64bits_update(state.get(), block.data(), n);
        at += n;
    }
    XXH64_hash_t stored;
    return readAt(fd, &stored, kSumBytes, body) && XXH3_64bits_digest(state.get()) == stored;
}

// Opens and checks one shard file against the key, the settings and the valid-point count;
// nullopt with the reason otherwise.
std::optional<Shard> openShard(const std::filesystem::path& path, const std::string& key,
                               const FeatureSettings& s, size_t n, std::string& why) {
    Shard sh{path.filename().string(), std::make_shared<Fd>(path)};
    size_t nameBegin = 0, nameEnd = 0;
    parseShardName(sh.name, nameBegin, nameEnd);
    const int fd = sh.file->fd;
    struct stat st {};
    if (fd < 0 || ::fstat(fd, &st) != 0 || st.st_size < 0) return why = "cannot be read", std::nullopt;
    const uint64_t size = uint64_t(st.st_size);
    Reader r;
    r.bytes.resize(size_t(std::min<uint64_t>(size, 4096)));
    if (!readAt(fd, r.bytes.data(), r.bytes.size(), 0) || !magicIs(r, kShardMagic))
        return why = "not a shard of this version", std::nullopt;
    if (r.getString() != key) return why = "of another cache key", std::nullopt;
    sh.begin = r.get<uint64_t>(), sh.end = r.get<uint64_t>();
    const int32_t lb = r.get<int32_t>(), hb = r.get<int32_t>(), fo = r.get<int32_t>(), ef = r.get<int32_t>();
    const float lo = r.get<float>(), hi = r.get<float>();
    sh.rawOffset = r.get<uint64_t>(), sh.filteredOffset = r.get<uint64_t>();
    sh.headerEnd = r.at;
    if (!r.ok || sh.begin != nameBegin || sh.end != nameEnd)
        return why = "header does not match its name", std::nullopt;
    if (sh.begin >= sh.end || sh.end > n)
        return why = "range [" + std::to_string(sh.begin) + ", " + std::to_string(sh.end) +
                     ") is not inside the grid's " + std::to_string(n) + " valid points",
               std::nullopt;
    if (lb != s.lumBins || hb != s.hueBins || fo != s.fftOrder || ef != EvalFloats || lo != s.lumMinLog2 ||
        hi != s.lumMaxLog2)
        return why = "of other feature settings", std::nullopt;
    // The layout, checked without sums that could wrap: header + arrays <= raw <= filtered, each
    // section holds m maps, and the filtered section and the checksum end the file.
    const uint64_t m = sh.end - sh.begin, section = m * kMapBytes;
    const uint64_t front =
        m * (4 + s.lumBins + s.hueBins + s.fftCount()) * sizeof(float) + 2 * m * sizeof(double);
    if (size < kSumBytes || sh.rawOffset < sh.headerEnd || sh.rawOffset - sh.headerEnd < front ||
        sh.rawOffset > sh.filteredOffset || sh.filteredOffset > size - kSumBytes ||
        sh.filteredOffset - sh.rawOffset < section || size - kSumBytes - sh.filteredOffset != section)
        return why = "layout does not add up", std::nullopt;
    if (!checksumHolds(fd, size)) return why = "checksum mismatch", std::nullopt;
    return sh;
}

// Maps the raw or the filtered maps of every shard, back to back, into one range of memory
// (private: writes never reach the files). Null when a section is not page-aligned in memory or
// in its file, or mmap fails; the caller then reads the maps instead.
std::shared_ptr<void> mapSections(const std::vector<Shard>& shards, size_t n, bool raw) {
    const size_t page = size_t(::sysconf(_SC_PAGESIZE));
    const size_t bytes = n * kMapBytes, reserved = (bytes + page - 1) / page * page;
    for (const Shard& s : shards)
        if ((s.begin * kMapBytes) % page || (raw ? s.rawOffset : s.filteredOffset) % page) return nullptr;
    void* base = ::mmap(nullptr, reserved, PROT_NONE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
    if (base == MAP_FAILED) return nullptr;
    std::shared_ptr<void> region(base, [reserved](void* p) { ::munmap(p, reserved); });
    for (const Shard& s : shards) {
        void* at = static_cast<char*>(base) + s.begin * kMapBytes;
        const size_t len = (s.end - s.begin) * kMapBytes;
        // Populated read-only, then made writable: populating a writable private mapping would
        // copy every page at once; this way a page is copied only if something writes to it.
        void* got = ::mmap(at, len, PROT_READ, MAP_PRIVATE | MAP_FIXED | MAP_POPULATE, s.file->fd,
                           off_t(raw ? s.rawOffset : s.filteredOffset));
        if (got != at || ::mprotect(at, len, PROT_READ | PROT_WRITE) != 0) return nullptr;
    }
    return region;
}

// A chain of shards, each beginning where the last ended, from begin to end (breadth first over
// the boundaries, so shards of several layouts in one folder still give a cover); empty if none.
std::vector<size_t> findCover(const std::vector<Shard>& shards, size_t begin, size_t end) {
    std::multimap<size_t, size_t> from; // begin -> shard
    for (size_t k = 0; k < shards.size(); ++k)
        from.emplace(shards[k].begin, k);
    std::map<size_t, size_t> via; // boundary -> shard that reached it
    std::vector<size_t> frontier{begin};
    std::set<size_t> seen{begin};
    while (!frontier.empty() && !seen.count(end)) {
        std::vector<size_t> next;
        for (size_t at : frontier)
            for (auto [it, last] = from.equal_range(at); it != last; ++it)
                if (shards[it->second].end <= end && seen.insert(shards[it->second].end).second) {
                    via[shards[it->second].end] = it->second;
                    next.push_back(shards[it->second].end);
                }
        frontier = std::move(next);
    }
    std::vector<size_t> chain;
    if (!seen.count(end)) return chain;
    for (size_t at = end; at != begin; at = shards[chain.back()].begin)
        chain.push_back(via.at(at));
    std::reverse(chain.begin(), chain.end());
    return chain;
}

// The ranges of [0, n) that no shard touches.
std::vector<std::pair<size_t, size_t>> gaps(std::vector<Shard> shards, size_t n) {
    std::sort(shards.begin(), shards.end(), [](const Shard& a, const Shard& b) { return a.begin < b.begin; });
    std::vector<std::pair<size_t, size_t>> out;
    size_t reached = 0;
    for (const Shard& s : shards) {
        if (s.begin > reached) out.push_back({reached, s.begin});
        reached = std::max(reached, s.end);
    }
    if (reached < n) out.push_back({reached, n});
    if (out.empty()) out.push_back({0, n}); // overlapping shards with no chain through them
    return out;
}

void warn(const std::string& message) {
    std::fprintf(stderr, "probeplace: warning: %s\n", message.c_str());
}

} // namespace

FeatureCache::FeatureCache(std::filesystem::path dir, std::string key)
    : folder_(std::move(dir) / key), key_(std::move(key)) {}

void FeatureCache::writeGrid(const Grid& grid, const std::vector<uint32_t>& validGrid) const {
    Writer w;
    w.putArray(kGridMagic, 8);
    w.putString(key_);
    w.putArray(&grid.min.x, 3);
    w.put(grid.spacing);
    w.putArray(&grid.dims.x, 3);
    w.put(uint64_t(grid.state.size()));
    w.putArray(grid.state.data(), grid.state.size());
    w.put(uint64_t(validGrid.size()));
    w.putArray(validGrid.data(), validGrid.size());
    writeFileAtomic(folder_ / "grid.bin", w.sealed());
}

void FeatureCache::writeShard(size_t begin, size_t end, const FeatureSet& f, const EvalMaps& m,
                              size_t first) const {
    const FeatureSettings& s = f.settings;
    Writer w;
    w.putArray(kShardMagic, 8);
    w.putString(key_);
    w.put(uint64_t(begin));
    w.put(uint64_t(end));
    for (int v : {s.lumBins, s.hueBins, s.fftOrder, EvalFloats})
        w.put(int32_t(v));
    w.put(s.lumMinLog2);
    w.put(s.lumMaxLog2);
    const size_t offsetsAt = w.bytes.size();
    w.put(uint64_t(0));                               // rawOffset, filled in below
    w.put(uint64_t(0));                               // filteredOffset
    const size_t n = end - begin, at = begin - first; // at: where begin sits in f and m
    if (begin < first || at + n > f.count || at + n > m.count)
        throw std::logic_error("writeShard: the range is not in the features and maps given");
    w.putArray(f.light.data() + 4 * at, 4 * n);
    w.putArray(f.lum.data() + at * s.lumBins, n * s.lumBins);
    w.putArray(f.hue.data() + at * s.hueBins, n * s.hueBins);
    w.putArray(f.fft.data() + at * s.fftCount(), n * s.fftCount());
    w.putArray(m.rawNorm.data() + at, n);
    w.putArray(m.filteredNorm.data() + at, n);
    // The maps start on kMapAlign boundaries, so that a loader can map them straight into memory.
    const uint64_t rawOffset = alignUp(w.bytes.size()), filteredOffset = alignUp(rawOffset + n * kMapBytes);
    w.bytes.resize(rawOffset, '\0');
    w.putArray(m.raw.data() + at * EvalFloats, n * EvalFloats);
    w.bytes.resize(filteredOffset, '\0');
    w.putArray(m.filtered.data() + at * EvalFloats, n * EvalFloats);
    std::memcpy(w.bytes.data() + offsetsAt, &rawOffset, 8);
    std::memcpy(w.bytes.data() + offsetsAt + 8, &filteredOffset, 8);
    writeFileAtomic(folder_ / shardName(begin, end), w.sealed());
}

void FeatureCache::writeAll(const Grid& grid, const std::vector<uint32_t>& validGrid, const FeatureSet& f,
                            const EvalMaps& m) const {
    writeGrid(grid, validGrid);
    std::set<std::string> written;
    for (size_t b = 0; b < validGrid.size(); b += kShardPoints) {
        const size_t e = std::min(validGrid.size(), b + kShardPoints);
        writeShard(b, e, f, m);
        written.insert(shardName(b, e));
    }
    std::error_code ec;
    for (const auto& entry : std::filesystem::directory_iterator(folder_, ec)) {
        const std::string name = entry.path().filename().string();
        size_t b, e;
        if ((parseShardName(name, b, e) && !written.count(name)) || name == "plan.bin")
            std::filesystem::remove(entry.path(), ec);
    }
}

void FeatureCache::writePlan(const ShardPlan& plan) const {
    Writer w;
    w.putArray(kPlanMagic, 8);
    w.putString(key_);
    w.put(uint64_t(plan.shards));
    w.put(uint64_t(plan.validPoints));
    writeFileAtomic(folder_ / "plan.bin", w.sealed());
}

std::optional<ShardPlan> FeatureCache::loadPlan() const {
    Reader r;
    std::string why;
    std::error_code ec;
    if (!std::filesystem::exists(folder_ / "plan.bin", ec) || !readSealed(folder_ / "plan.bin", r, why) ||
        !magicIs(r, kPlanMagic) || r.getString() != key_)
        return std::nullopt;
    ShardPlan p;
    p.shards = r.get<uint64_t>();
    p.validPoints = r.get<uint64_t>();
    if (!r.ok || r.left() || p.shards < 1) return std::nullopt;
    return p;
}

bool FeatureCache::loadGrid(Grid& grid, std::vector<uint32_t>& validGrid, std::string* whyOut) const {
    std::string why;
    auto fail = [&](std::string w) {
        if (whyOut) *whyOut = std::move(w);
        return false;
    };
    Reader g;
    if (!readSealed(folder_ / "grid.bin", g, why)) return fail(why);
    if (!magicIs(g, kGridMagic)) return fail("not a grid file of this version");
    if (g.getString() != key_) return fail("of another cache key");
    g.getArray(&grid.min.x, 3);
    grid.spacing = g.get<float>();
    g.getArray(&grid.dims.x, 3);
    if (!g.ok || !std::isfinite(grid.min.x) || !std::isfinite(grid.min.y) || !std::isfinite(grid.min.z) ||
        !(grid.spacing > 0.0f) || !std::isfinite(grid.spacing))
        return fail("grid origin or spacing is not a finite position and a positive spacing");
    for (int d : {grid.dims.x, grid.dims.y, grid.dims.z})
        if (d < 1) return fail("grid dims are not positive");
    // Counts are checked against the bytes that are left before anything is sized by them.
    const uint64_t states = g.get<uint64_t>();
    if (!g.ok || states != grid.size() || states > g.left() || states > UINT32_MAX)
        return fail("point-state count does not match the grid dims");
    grid.state.resize(states);
    g.getArray(grid.state.data(), grid.state.size());
    size_t valid = 0;
    for (PointState s : grid.state) {
        if (uint8_t(s) > uint8_t(PointState::OutsideLevel)) return fail("a point state is out of range");
        valid += s == PointState::Valid;
    }
    const uint64_t count = g.get<uint64_t>();
    // The points with a probe: every valid point, or the adaptive grid's rendered subset of them.
    if (!g.ok || count > valid || count > g.left() / sizeof(uint32_t))
        return fail("count of points with a probe exceeds the valid points");
    validGrid.resize(count);
    g.getArray(validGrid.data(), validGrid.size());
    if (!g.ok || g.left()) return fail("length does not match its counts");
    // Valid points, each once (in grid order, or the adaptive grid's order of rendering).
    std::vector<bool> seen(grid.size(), false);
    for (size_t v = 0; v < validGrid.size(); ++v) {
        if (validGrid[v] >= grid.size() || !grid.valid(validGrid[v]) || seen[validGrid[v]])
            return fail("entry " + std::to_string(v) +
                        " of the points with a probe is not a valid grid "
                        "point, or is listed twice");
        seen[validGrid[v]] = true;
    }
    return true;
}

size_t FeatureCache::cleanTemporaries(double olderThanSeconds) const {
    size_t removed = 0;
    std::error_code ec;
    const auto now = std::filesystem::file_time_type::clock::now();
    for (const auto& entry : std::filesystem::directory_iterator(folder_, ec)) {
        if (!isTemporary(entry.path().filename().string()) || !entry.is_regular_file(ec)) continue;
        const auto written = std::filesystem::last_write_time(entry.path(), ec);
        if (ec || std::chrono::duration<double>(now - written).count() < olderThanSeconds) continue;
        removed += std::filesystem::remove(entry.path(), ec);
    }
    return removed;
}

namespace {

// Every sound shard of a folder; the others, and the names that are no cache file at all, noted.
// Only the files whose names overlap [lo, hi) are opened (a shard checks its own range without
// reading the whole cache).
std::vector<Shard> scanShards(const std::filesystem::path& folder, const std::string& key,
                              const FeatureSettings& s, size_t n, std::vector<std::string>& notes,
                              size_t lo = 0, size_t hi = SIZE_MAX) {
    std::vector<Shard> shards;
    std::error_code ec;
    for (const auto& entry : std::filesystem::directory_iterator(folder, ec)) {
        const std::string name = entry.path().filename().string();
        size_t b, e;
        if (name == "grid.bin" || name == "plan.bin" || isTemporary(name) ||
            (name == "bake" && entry.is_directory(ec)))
            continue;
        if (!parseShardName(name, b, e)) {
            if (lo == 0 && hi == SIZE_MAX)
                warn((folder / name).string() + ": not a feature-cache file; ignored");
            notes.push_back(name + ": not a feature-cache file; ignored");
            continue;
        }
        if (e <= lo || b >= hi) continue;
        std::string why;
        if (auto sh = openShard(entry.path(), key, s, n, why))
            shards.push_back(std::move(*sh));
        else
            notes.push_back(name + ": " + why + "; not used");
    }
    return shards;
}

// The features and norms of one shard into out (front of the file, after its header).
bool readFront(const Shard& sh, const FeatureSettings& s, FeatureSet& fs, EvalMaps& maps) {
    Reader r;
    r.bytes.resize(sh.rawOffset);
    if (!readAt(sh.file->fd, r.bytes.data(), sh.rawOffset, 0)) return false;
    r.at = sh.headerEnd;
    const size_t m = sh.end - sh.begin;
    r.getArray(fs.light.data() + 4 * sh.begin, 4 * m);
    r.getArray(fs.lum.data() + sh.begin * s.lumBins, m * s.lumBins);
    r.getArray(fs.hue.data() + sh.begin * s.hueBins, m * s.hueBins);
    r.getArray(fs.fft.data() + sh.begin * s.fftCount(), m * s.fftCount());
    r.getArray(maps.rawNorm.data() + sh.begin, m);
    r.getArray(maps.filteredNorm.data() + sh.begin, m);
    if (!r.ok) return false;
    // A checksum guards against damage, not against a writer that stored nonsense.
    return allFinite(fs.light.data() + 4 * sh.begin, 4 * m) &&
           allFinite(fs.lum.data() + sh.begin * s.lumBins, m * s.lumBins) &&
           allFinite(fs.hue.data() + sh.begin * s.hueBins, m * s.hueBins) &&
           allFinite(fs.fft.data() + sh.begin * s.fftCount(), m * s.fftCount()) &&
           std::all_of(maps.rawNorm.begin() + sh.begin, maps.rawNorm.begin() + sh.end,
                       [](double v) { return std::isfinite(v); }) &&
           std::all_of(maps.filteredNorm.begin() + sh.begin, maps.filteredNorm.begin() + sh.end,
                       [](double v) { return std::isfinite(v); });
}

} // namespace

bool FeatureCache::covers(size_t begin, size_t end, size_t n, const FeatureSettings& s) const {
    std::vector<std::string> notes;
    return begin == end || !findCover(scanShards(folder_, key_, s, n, notes, begin, end), begin, end).empty();
}

bool FeatureCache::load(CachedProbes& out, const FeatureSettings& s, CacheScan* scanOut) const {
    CacheScan local;
    CacheScan& scan = scanOut ? *scanOut : local;
    std::error_code ec;
    if (!std::filesystem::is_directory(folder_, ec)) return false;
    cleanTemporaries();
    std::string why;
    if (!std::filesystem::exists(folder_ / "grid.bin", ec)) return false;
    if (!loadGrid(out.grid, out.validGrid, &why)) {
        scan.notes.push_back("grid.bin: " + why + "; not used");
        return false;
    }
    scan.gridSound = true;
    const size_t n = out.validGrid.size();
    if (std::filesystem::exists(folder_ / "plan.bin", ec)) {
        scan.plan = loadPlan();
        if (!scan.plan || scan.plan->validPoints != n) {
            scan.plan.reset();
            scan.notes.push_back("plan.bin: unsound or of another grid; not used");
        }
    }
    std::vector<Shard> sound = scanShards(folder_, key_, s, n, scan.notes);
    const std::vector<size_t> chain = findCover(sound, 0, n);
    if (chain.empty()) {
        scan.missing = gaps(sound, n);
        return false;
    }
    std::vector<Shard> shards;
    for (size_t k : chain)
        shards.push_back(sound[k]);

    // Every shard's features and norms.
    out.features.settings = s;
    out.features.resize(n);
    EvalMaps& maps = out.maps;
    maps.count = n;
    maps.rawNorm.assign(n, 0.0);
    maps.filteredNorm.assign(n, 0.0);
    for (const Shard& sh : shards)
        if (!readFront(sh, s, out.features, maps)) {
            scan.notes.push_back(sh.name + ": holds values that are not finite; not used");
            scan.missing = {{sh.begin, sh.end}};
            return false;
        }

    // The maps: mapped from the files where they are page-aligned (those this program writes),
    // else read.
    for (const bool raw : {true, false}) {
        FloatStore& store = raw ? maps.raw : maps.filtered;
        if (std::shared_ptr<void> region = mapSections(shards, n, raw)) {
            float* data = static_cast<float*>(region.get()); // before the move below
            store.view(data, n * EvalFloats, std::move(region));
            continue;
        }
        store.resize(n * EvalFloats);
        for (const Shard& sh : shards)
            if (!readAt(sh.file->fd, store.data() + sh.begin * EvalFloats, (sh.end - sh.begin) * kMapBytes,
                        raw ? sh.rawOffset : sh.filteredOffset))
                return false;
    }
    return true;
}

std::optional<std::string> missingShards(const CacheScan& scan, const std::filesystem::path& folder) {
    if (!scan.gridSound || !scan.plan || scan.missing.empty()) return std::nullopt;
    const ShardPlan& p = *scan.plan;
    std::string list;
    size_t count = 0;
    for (size_t i = 0; i < p.shards; ++i) {
        const size_t b = p.begin(i), e = p.end(i);
        const bool hit = std::any_of(scan.missing.begin(), scan.missing.end(),
                                     [&](const auto& g) { return g.first < e && b < g.second; });
        if (!hit) continue;
        if (count++ < 20)
            list += (list.empty() ? "" : ", ") + std::to_string(i) + "/" + std::to_string(p.shards) +
                    " (valid points " + std::to_string(b) + ".." + std::to_string(e) + ")";
    }
    if (!count) return std::nullopt;
    if (count > 20) list += " and " + std::to_string(count - 20) + " more";
    return folder.string() + ": the feature cache made by render-cache is incomplete: shard(s) " + list +
           " missing; expected every shard to have run (`probeplace render-cache SCENE --shard I/" +
           std::to_string(p.shards) +
           " --cache DIR` with the same render options), or remove the folder to " + "render here";
}

} // namespace pp
