// A seeded mutation loop for the fuzz targets where libFuzzer is not at hand (gcc builds, CI):
// it mutates the seed files byte-wise and token-wise (numbers swapped for hostile ones: 1e309,
// 1e30, -1, 2^32+1, nan), feeds each input to LLVMFuzzerTestOneInput, and stops after --runs
// inputs or --seconds. A target aborts on a finding; an input that runs longer than --timeout
// seconds ends the process by SIGALRM (a hang). The input being run is kept in
// fuzz-current-input while it runs, so a finding can be replayed: FUZZ_TARGET that-file.
//   fuzz_scene [--runs N] [--seconds S] [--seed K] [--timeout T] SEED_FILE_OR_DIR...
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <unistd.h>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

namespace {

using Bytes = std::string;

const char* const kTokens[] = {"1e309",      "-1e309", "1e30",   "-1e30",      "1e38",
                               "1e300",      "1e-300", "1e25",   "1e6",        "1000001",
                               "-1",         "0",      "-0",     "4294967297", "18446744073709551615",
                               "2147483648", "nan",    "inf",    "null",       "true",
                               "[]",         "{}",     "\"\"",   "[1,2]",      "[0,0,0]",
                               "[1e30,0,0]", "0.5",    "100000", "65536"};

Bytes readFile(const std::filesystem::path& p) {
    std::ifstream f(p, std::ios::binary);
    return Bytes(std::istreambuf_iterator<char>(f), {});
}

/// One mutation of b: byte flips and sets, inserts and deletes of ranges, a number token
/// replaced by a hostile one, or a splice with another seed.
Bytes mutate(Bytes b, const std::vector<Bytes>& seeds, std::mt19937_64& rng) {
    auto pick = [&](size_t n) { return n ? size_t(rng() % n) : size_t(0); };
    const int rounds = 1 + int(rng() % 4);
    for (int r = 0; r < rounds; ++r) {
        switch (rng() % 7) {
        case 0:
            if (!b.empty()) b[pick(b.size())] ^= char(1u << (rng() % 8));
            break;
        case 1:
            if (!b.empty()) b[pick(b.size())] = char(rng());
            break;
        case 2: {
            const size_t at = pick(b.size() + 1), n = 1 + pick(8);
            Bytes ins;
            for (size_t k = 0; k < n; ++k)
                ins += char(rng());
            b.insert(at, ins);
            break;
        }
        case 3:
            if (!b.empty()) {
                const size_t at = pick(b.size());
                b.erase(at, 1 + pick(std::min<size_t>(16, b.size() - at)));
            }
            break;
        case 4:
        case 5: {
            // A number (a run of digits, '.', 'e', '-', '+') becomes a hostile token.
            if (b.empty()) break;
            size_t at = pick(b.size());
            const auto isNum = [](char c) {
                return (c >= '0' && c <= '9') || c == '.' || c == 'e' || c == '-' || c == '+';
            };
            while (at < b.size() && !(b[at] >= '0' && b[at] <= '9'))
                ++at;
            if (at >= b.size()) break;
            size_t end = at;
            while (end < b.size() && isNum(b[end]))
                ++end;
            while (at > 0 && isNum(b[at - 1]))
                --at;
            b.replace(at, end - at, kTokens[pick(std::size(kTokens))]);
            break;
        }
        default: {
            const Bytes& o = seeds[pick(seeds.size())];
            const size_t cut = pick(b.size() + 1), from = pick(o.size() + 1);
            b = b.substr(0, cut) + o.substr(from, pick(o.size() - from + 1));
            break;
        }
        }
    }
    return b;
}

} // namespace

int main(int argc, char** argv) {
    long runs = -1;
    double seconds = -1;
    uint64_t seed = 1;
    unsigned timeout = 20;
    std::vector<Bytes> seeds;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--runs" && i + 1 < argc)
            runs = std::atol(argv[++i]);
        else if (a == "--seconds" && i + 1 < argc)
            seconds = std::atof(argv[++i]);
        else if (a == "--seed" && i + 1 < argc)
            seed = std::strtoull(argv[++i], nullptr, 10);
        else if (a == "--timeout" && i + 1 < argc)
            timeout = unsigned(std::atoi(argv[++i]));
        else if (std::filesystem::is_directory(a)) {
            for (const auto& e : std::filesystem::directory_iterator(a))
                if (e.is_regular_file()) seeds.push_back(readFile(e.path()));
        } else if (std::filesystem::is_regular_file(a)) {
            seeds.push_back(readFile(a));
        } else {
            std::fprintf(stderr, "fuzz: %s: not a seed file or folder, nor an option\n", a.c_str());
            return 2;
        }
    }
    if (seeds.empty()) {
        std::fprintf(stderr, "usage: %s [--runs N] [--seconds S] [--seed K] [--timeout T] SEEDS...\n",
                     argv[0]);
        return 2;
    }
    if (runs < 0 && seconds < 0) runs = 1000;
    std::mt19937_64 rng(seed);
    const auto t0 = std::chrono::steady_clock::now();
    long n = 0;
    const std::string current = "fuzz-current-input." + std::to_string(::getpid());
    for (; runs < 0 || n < runs; ++n) {
        const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (seconds >= 0 && elapsed >= seconds) break;
        // Every seed once unchanged, then mutants.
        const Bytes in = size_t(n) < seeds.size() ? seeds[size_t(n)]
                                                  : mutate(seeds[size_t(rng() % seeds.size())], seeds, rng);
        std::ofstream(current, std::ios::binary | std::ios::trunc) << in;
        ::alarm(timeout);
        LLVMFuzzerTestOneInput(reinterpret_cast<const uint8_t*>(in.data()), in.size());
        ::alarm(0);
    }
    std::remove(current.c_str());
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("fuzz: %ld inputs from %zu seeds in %.1f s (seed %llu), no finding\n", n, seeds.size(),
                elapsed, (unsigned long long)seed);
    return 0;
}
