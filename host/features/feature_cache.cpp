// Binary files of the feature cache; see feature_cache.hpp. Little-endian
// host layout, a magic and the key at the top of each file.
#include "features/feature_cache.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>

#include "core/atomic_file.hpp"

namespace pp {
namespace {

constexpr char kGridMagic[8] = {'P', 'P', 'G', 'R', 'I', 'D', '0', '1'};
constexpr char kShardMagic[8] = {'P', 'P', 'F', 'E', 'A', 'T', '0', '1'};

struct Writer {
    std::string bytes;
    template <class T> void put(const T& v) { bytes.append(reinterpret_cast<const char*>(&v), sizeof v); }
    template <class T> void putArray(const T* v, size_t n) { bytes.append(reinterpret_cast<const char*>(v), n * sizeof(T)); }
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
    for (int v : {s.lumBins, s.hueBins, s.fftOrder, EvalFloats}) w.put(int32_t(v));
    w.put(s.lumMinLog2);
    w.put(s.lumMaxLog2);
    const size_t n = end - begin;
    w.putArray(f.light.data() + 4 * begin, 4 * n);
    w.putArray(f.lum.data() + begin * s.lumBins, n * s.lumBins);
    w.putArray(f.hue.data() + begin * s.hueBins, n * s.hueBins);
    w.putArray(f.fft.data() + begin * s.fftCount(), n * s.fftCount());
    w.putArray(m.raw.data() + begin * EvalFloats, n * EvalFloats);
    w.putArray(m.filtered.data() + begin * EvalFloats, n * EvalFloats);
    w.putArray(m.rawNorm.data() + begin, n);
    w.putArray(m.filteredNorm.data() + begin, n);
    char name[64];
    std::snprintf(name, sizeof name, "shard-%08zu-%08zu.bin", begin, end);
    writeFileAtomic(folder_ / name, w.bytes);
}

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

    out.features.settings = s;
    out.features.resize(n);
    out.maps.resize(n);
    std::vector<std::pair<size_t, size_t>> covered;
    for (const auto& entry : std::filesystem::directory_iterator(folder_, ec)) {
        const std::string name = entry.path().filename().string();
        if (name.rfind("shard-", 0) != 0 || entry.path().extension() != ".bin") continue;
        Reader r;
        if (!readFile(entry.path(), r) || !magicIs(r, kShardMagic) || r.getString() != key_) return false;
        const size_t begin = r.get<uint64_t>(), end = r.get<uint64_t>();
        const int32_t lb = r.get<int32_t>(), hb = r.get<int32_t>(), fo = r.get<int32_t>(), ef = r.get<int32_t>();
        const float lo = r.get<float>(), hi = r.get<float>();
        if (!r.ok || begin >= end || end > n || lb != s.lumBins || hb != s.hueBins || fo != s.fftOrder ||
            ef != EvalFloats || lo != s.lumMinLog2 || hi != s.lumMaxLog2)
            return false;
        const size_t m = end - begin;
        FeatureSet& f = out.features;
        r.getArray(f.light.data() + 4 * begin, 4 * m);
        r.getArray(f.lum.data() + begin * s.lumBins, m * s.lumBins);
        r.getArray(f.hue.data() + begin * s.hueBins, m * s.hueBins);
        r.getArray(f.fft.data() + begin * s.fftCount(), m * s.fftCount());
        r.getArray(out.maps.raw.data() + begin * EvalFloats, m * EvalFloats);
        r.getArray(out.maps.filtered.data() + begin * EvalFloats, m * EvalFloats);
        r.getArray(out.maps.rawNorm.data() + begin, m);
        r.getArray(out.maps.filteredNorm.data() + begin, m);
        if (!r.ok || r.at != r.bytes.size()) return false;
        covered.push_back({begin, end});
    }
    // The shards must cover [0, n) exactly once.
    std::sort(covered.begin(), covered.end());
    size_t next = 0;
    for (auto [b, e] : covered) {
        if (b != next) return false;
        next = e;
    }
    return next == n;
}

} // namespace pp
