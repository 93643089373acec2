// Binary files of the feature cache; see feature_cache.hpp. Little-endian
// host layout, a magic and the key at the top of each file.
#include "features/feature_cache.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/atomic_file.hpp"

namespace pp {
namespace {

constexpr char kGridMagic[8] = {'P', 'P', 'G', 'R', 'I', 'D', '0', '1'};
// Version 02: the maps sit on kMapAlign boundaries of the file (see writeShard).
constexpr char kShardMagic[8] = {'P', 'P', 'F', 'E', 'A', 'T', '0', '2'};
constexpr size_t kMapBytes = EvalFloats * sizeof(float); ///< one evaluation map
// 64 KiB: a multiple of the page size on every Linux target (4, 16 or 64 KiB pages).
constexpr uint64_t kMapAlign = 65536;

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
};

struct Reader {
    std::string bytes;
    size_t at = 0;
    bool ok = true;
    template <class T> T get() {
        T v{};
        if (at + sizeof v > bytes.size()) return ok = false, v;
        std::memcpy(&v, bytes.data() + at, sizeof v);
        at += sizeof v;
        return v;
    }
    template <class T> void getArray(T* v, size_t n) {
        if (at + n * sizeof(T) > bytes.size()) return void(ok = false);
        std::memcpy(v, bytes.data() + at, n * sizeof(T));
        at += n * sizeof(T);
    }
    std::string getString() {
        const uint32_t n = get<uint32_t>();
        if (!ok || at + n > bytes.size()) return ok = false, std::string();
        std::string s = bytes.substr(at, n);
        at += n;
        return s;
    }
};

bool readFile(const std::filesystem::path& p, Reader& r) {
    std::error_code ec;
    const auto size = std::filesystem::file_size(p, ec);
    std::ifstream f(p, std::ios::binary);
    if (ec || !f) return false;
    r.bytes.resize(size); // one read: a stream iterator costs more than the disk
    f.read(r.bytes.data(), std::streamsize(size));
    return bool(f);
}

bool magicIs(Reader& r, const char (&magic)[8]) {
    char m[8];
    r.getArray(m, 8);
    return r.ok && std::memcmp(m, magic, 8) == 0;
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
    writeFileAtomic(folder_ / "grid.bin", w.bytes);
}

void FeatureCache::writeShard(size_t begin, size_t end, const FeatureSet& f, const EvalMaps& m) const {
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
    w.put(uint64_t(0)); // rawOffset, filled in below
    w.put(uint64_t(0)); // filteredOffset
    const size_t n = end - begin;
    w.putArray(f.light.data() + 4 * begin, 4 * n);
    w.putArray(f.lum.data() + begin * s.lumBins, n * s.lumBins);
    w.putArray(f.hue.data() + begin * s.hueBins, n * s.hueBins);
    w.putArray(f.fft.data() + begin * s.fftCount(), n * s.fftCount());
    w.putArray(m.rawNorm.data() + begin, n);
    w.putArray(m.filteredNorm.data() + begin, n);
    // The maps start on kMapAlign boundaries, so that a loader can map them straight into memory.
    const uint64_t rawOffset = alignUp(w.bytes.size()), filteredOffset = alignUp(rawOffset + n * kMapBytes);
    w.bytes.resize(rawOffset, '\0');
    w.putArray(m.raw.data() + begin * EvalFloats, n * EvalFloats);
    w.bytes.resize(filteredOffset, '\0');
    w.putArray(m.filtered.data() + begin * EvalFloats, n * EvalFloats);
    std::memcpy(w.bytes.data() + offsetsAt, &rawOffset, 8);
    std::memcpy(w.bytes.data() + offsetsAt + 8, &filteredOffset, 8);
    char name[64];
    std::snprintf(name, sizeof name, "shard-%08zu-%08zu.bin", begin, end);
    writeFileAtomic(folder_ / name, w.bytes);
}

namespace {

struct Fd {
    int fd;
    explicit Fd(const std::filesystem::path& p) : fd(::open(p.c_str(), O_RDONLY | O_CLOEXEC)) {}
    ~Fd() {
        if (fd >= 0) ::close(fd);
    }
    Fd(const Fd&) = delete;
    Fd& operator=(const Fd&) = delete;
};

// One shard file, its header read and its front (features and norms) copied out. The file stays
// open from the header check to the mapping, so what is mapped is what was checked.
struct Shard {
    std::shared_ptr<Fd> file;
    size_t begin = 0, end = 0;
    uint64_t rawOffset = 0, filteredOffset = 0;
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

// Reads [0, n) of a file into r.
bool readPrefix(int fd, size_t n, Reader& r) {
    r.bytes.resize(n);
    return readAt(fd, r.bytes.data(), n, 0);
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

} // namespace

bool FeatureCache::load(CachedProbes& out, const FeatureSettings& s) const {
    std::error_code ec;
    if (!std::filesystem::is_directory(folder_, ec)) return false;
    Reader g;
    if (!readFile(folder_ / "grid.bin", g) || !magicIs(g, kGridMagic) || g.getString() != key_) return false;
    g.getArray(&out.grid.min.x, 3);
    out.grid.spacing = g.get<float>();
    g.getArray(&out.grid.dims.x, 3);
    out.grid.state.resize(g.get<uint64_t>());
    if (!g.ok || out.grid.state.size() != out.grid.size()) return false;
    g.getArray(out.grid.state.data(), out.grid.state.size());
    out.validGrid.resize(g.get<uint64_t>());
    if (!g.ok || out.validGrid.size() > out.grid.size()) return false;
    g.getArray(out.validGrid.data(), out.validGrid.size());
    if (!g.ok) return false;
    const size_t n = out.validGrid.size();

    // Every shard's header, features and norms.
    out.features.settings = s;
    out.features.resize(n);
    EvalMaps& maps = out.maps;
    maps.count = n;
    maps.rawNorm.assign(n, 0.0);
    maps.filteredNorm.assign(n, 0.0);
    std::vector<Shard> shards;
    for (const auto& entry : std::filesystem::directory_iterator(folder_, ec)) {
        const std::string name = entry.path().filename().string();
        if (name.rfind("shard-", 0) != 0 || entry.path().extension() != ".bin") continue;
        Shard sh{std::make_shared<Fd>(entry.path())};
        const int fd = sh.file->fd;
        struct stat st {};
        if (fd < 0 || ::fstat(fd, &st) != 0 || st.st_size < 0) return false;
        const uint64_t size = uint64_t(st.st_size);
        Reader r;
        if (!readPrefix(fd, std::min<uint64_t>(size, 4096), r) || !magicIs(r, kShardMagic) ||
            r.getString() != key_)
            return false;
        sh.begin = r.get<uint64_t>(), sh.end = r.get<uint64_t>();
        const int32_t lb = r.get<int32_t>(), hb = r.get<int32_t>(), fo = r.get<int32_t>(),
                      ef = r.get<int32_t>();
        const float lo = r.get<float>(), hi = r.get<float>();
        sh.rawOffset = r.get<uint64_t>(), sh.filteredOffset = r.get<uint64_t>();
        if (!r.ok || sh.begin >= sh.end || sh.end > n || lb != s.lumBins || hb != s.hueBins ||
            fo != s.fftOrder || ef != EvalFloats || lo != s.lumMinLog2 || hi != s.lumMaxLog2)
            return false;
        // The layout, checked without sums that could wrap: header < raw <= filtered, each section
        // holds m maps, and the filtered section ends the file.
        const uint64_t m = sh.end - sh.begin, section = m * kMapBytes;
        if (sh.rawOffset < r.at || sh.rawOffset > sh.filteredOffset || sh.filteredOffset > size ||
            sh.filteredOffset - sh.rawOffset < section || size - sh.filteredOffset != section)
            return false;
        const size_t at = r.at;
        if (!readPrefix(fd, sh.rawOffset, r)) return false;
        r.at = at;
        FeatureSet& fs = out.features;
        r.getArray(fs.light.data() + 4 * sh.begin, 4 * m);
        r.getArray(fs.lum.data() + sh.begin * s.lumBins, m * s.lumBins);
        r.getArray(fs.hue.data() + sh.begin * s.hueBins, m * s.hueBins);
        r.getArray(fs.fft.data() + sh.begin * s.fftCount(), m * s.fftCount());
        r.getArray(maps.rawNorm.data() + sh.begin, m);
        r.getArray(maps.filteredNorm.data() + sh.begin, m);
        if (!r.ok || r.at > sh.rawOffset) return false;
        shards.push_back(sh);
    }
    // The shards must cover [0, n) exactly once.
    std::sort(shards.begin(), shards.end(), [](const Shard& a, const Shard& b) { return a.begin < b.begin; });
    size_t next = 0;
    for (const Shard& sh : shards) {
        if (sh.begin != next) return false;
        next = sh.end;
    }
    if (next != n) return false;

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

} // namespace pp
