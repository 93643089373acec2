// Rendered probes kept in memory across runs on one scene: a second place() of the scene (on
// another device, tests/place/test_platforms.cpp) takes every probe the first rendered from here
// and renders only the others. A probe's pixels are a pure function of the scene, its position,
// its id and the render options (ProbeRenderer::render), so the memo gives exactly the bits a
// render would. It serves one scene: the key does not name it.
#pragma once
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <span>
#include <tuple>
#include <vector>

#include <glm/glm.hpp>

namespace pp {

struct RenderOptions;

class RenderMemo {
  public:
    /// Renders the probes (planar, probe k at out + k*3*W*H) this memo lacks with renderMissing
    /// (same arguments as ProbeRenderer::render, in the order given), keeps them, and copies the
    /// others from it. Thread-safe.
    using RenderFn = std::function<void(std::span<const glm::vec3>, std::span<const uint64_t>, float*)>;
    void render(std::span<const glm::vec3> positions, std::span<const uint64_t> probeIds,
                const RenderOptions& options, float* out, const RenderFn& renderMissing);
    /// Probes held.
    size_t size() const;

  private:
    // The position's bits, the id, then what of the options changes pixels.
    using Key = std::tuple<uint32_t, uint32_t, uint32_t, uint64_t, int, int, int, int, uint64_t, bool, bool,
                           bool, bool, int>;
    static Key keyOf(glm::vec3 position, uint64_t id, const RenderOptions& o);
    mutable std::mutex mutex_;
    std::map<Key, std::vector<float>> probes_;
};

} // namespace pp
