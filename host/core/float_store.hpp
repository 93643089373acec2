// A float array that either owns its memory or views memory kept alive by someone else, such
// as the feature cache's files mapped into memory (features/feature_cache.cpp). A cached
// re-run then reads its 126 MB of evaluation maps without copying them.
#pragma once
#include <algorithm>
#include <cstddef>
#include <memory>
#include <vector>

namespace pp {

class FloatStore {
  public:
    FloatStore() = default;
    /// Copies are always owned, so that writing to one never shows in another.
    FloatStore(const FloatStore& other) : own_(other.begin(), other.end()) { point(); }
    FloatStore& operator=(const FloatStore& other) {
        if (this != &other) {
            own_.assign(other.begin(), other.end());
            keep_.reset();
            point();
        }
        return *this;
    }
    FloatStore(FloatStore&& other) noexcept { *this = std::move(other); }
    FloatStore& operator=(FloatStore&& other) noexcept {
        if (this == &other) return *this;
        const bool viewing = other.keep_ != nullptr;
        own_ = std::move(other.own_);
        keep_ = std::move(other.keep_);
        data_ = viewing ? other.data_ : own_.data();
        size_ = other.size_;
        other.own_.clear();
        other.data_ = nullptr;
        other.size_ = 0;
        return *this;
    }

    /// Views n floats at data, valid while keepAlive lives. Writes go to that memory. Without a
    /// keepAlive nothing guards the memory, so the floats are copied instead.
    void view(float* data, size_t n, std::shared_ptr<void> keepAlive) {
        if (!keepAlive) {
            own_.assign(data, data + n);
            keep_.reset();
            point();
            return;
        }
        own_.clear();
        own_.shrink_to_fit();
        keep_ = std::move(keepAlive);
        data_ = data;
        size_ = n;
    }
    /// Owned storage of n floats (what it held is kept, new floats are 0).
    void resize(size_t n) {
        if (keep_) {
            own_.assign(data_, data_ + std::min(n, size_));
            keep_.reset();
        }
        own_.resize(n, 0.0f);
        point();
    }

    bool viewing() const { return keep_ != nullptr; }
    size_t size() const { return size_; }
    float* data() { return data_; }
    const float* data() const { return data_; }
    float* begin() { return data_; }
    float* end() { return data_ + size_; }
    const float* begin() const { return data_; }
    const float* end() const { return data_ + size_; }
    float& operator[](size_t i) { return data_[i]; }
    const float& operator[](size_t i) const { return data_[i]; }
    bool operator==(const FloatStore& other) const {
        return std::equal(begin(), end(), other.begin(), other.end());
    }

  private:
    void point() {
        data_ = own_.data();
        size_ = own_.size();
    }

    std::vector<float> own_;
    std::shared_ptr<void> keep_; ///< what keeps a viewed range alive; null when owned
    float* data_ = nullptr;
    size_t size_ = 0;
};

} // namespace pp
