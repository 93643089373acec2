// What OpenImageIO's batched TextureSystem::texture() saves over single lookups, on one texture:
// ns per bilinear lookup (no MIP) at random (s, t), single thread, handle and per-thread record
// resolved once, the options object built once. Not part of the build:
//   g++ -O2 -std=c++20 tools/oiio_batch_cost.cpp $(pkg-config --cflags --libs OpenImageIO) -o
//   /tmp/oiio_batch_cost /tmp/oiio_batch_cost TEXTURE.png [lookups]
#include <OpenImageIO/texture.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

int main(int argc, char** argv) {
    if (argc < 2) {
        std::fprintf(stderr, "usage: oiio_batch_cost TEXTURE [lookups]\n");
        return 2;
    }
    const long n = argc > 2 ? std::atol(argv[2]) : 2000000;
    OIIO::TextureSystem* ts = OIIO::TextureSystem::create(false);
    ts->attribute("autotile", 64);
    const OIIO::ustring name(argv[1]);
    OIIO::TextureSystem::TextureHandle* h = ts->get_texture_handle(name);
    OIIO::TextureSystem::Perthread* pt = ts->get_perthread_info();
    std::vector<float> s(n), t(n);
    unsigned long long z = 1;
    for (long k = 0; k < n; ++k) {
        z = z * 6364136223846793005ull + 1442695040888963407ull;
        s[k] = float(z >> 40) * 0x1p-24f;
        t[k] = float((z >> 16) & 0xffffff) * 0x1p-24f;
    }
    float sink = 0.0f;
    using Clock = std::chrono::steady_clock;
    // Single lookups.
    OIIO::TextureOpt opt;
    opt.interpmode = OIIO::TextureOpt::InterpBilinear;
    opt.mipmode = OIIO::TextureOpt::MipModeNoMIP;
    float v[4];
    auto t0 = Clock::now();
    for (long k = 0; k < n; ++k) {
        ts->texture(h, pt, opt, s[k], t[k], 0, 0, 0, 0, 3, v);
        sink += v[0];
    }
    const double single = std::chrono::duration<double>(Clock::now() - t0).count() / n * 1e9;
    // Batches of Tex::BatchWidth.
    OIIO::TextureOptBatch bopt;
    bopt.interpmode = OIIO::Tex::InterpMode::Bilinear;
    bopt.mipmode = OIIO::Tex::MipMode::NoMIP;
    const int B = OIIO::Tex::BatchWidth;
    std::vector<float> zeros(B, 0.0f), out(size_t(B) * 3);
    t0 = Clock::now();
    for (long k = 0; k + B <= n; k += B) {
        ts->texture(h, pt, bopt, OIIO::Tex::RunMaskOn, &s[k], &t[k], zeros.data(), zeros.data(), zeros.data(),
                    zeros.data(), 3, out.data());
        sink += out[0];
    }
    const double batched = std::chrono::duration<double>(Clock::now() - t0).count() / (n / B * B) * 1e9;
    std::printf("%s: %ld lookups, single %.0f ns, batched (%d wide) %.0f ns per lookup (sink %g)\n", argv[1],
                n, single, B, batched, double(sink));
    OIIO::TextureSystem::destroy(ts);
    return 0;
}
