// AlignedBuffer: a fixed-size float array on a 64-byte boundary, allocated
// once. Every vector the engine reads lives in one: Eigen peels unaligned
// heads differently, which changes the order of a sum and so the last bit of
// a result; with aligned buffers two Monitors give bit-identical reports.
#pragma once

#include <algorithm>
#include <cstddef>
#include <memory>
#include <new>
#include <span>

namespace lsre::models {

class AlignedBuffer {
 public:
  AlignedBuffer() = default;
  explicit AlignedBuffer(std::size_t floats)
      : data_(static_cast<float*>(::operator new(std::max<std::size_t>(floats, 1) * sizeof(float), kAlignment))),
        size_(floats) {
    std::fill(data_.get(), data_.get() + size_, 0.0F);
  }

  [[nodiscard]] float* data() noexcept { return data_.get(); }
  [[nodiscard]] const float* data() const noexcept { return data_.get(); }
  [[nodiscard]] std::size_t size() const noexcept { return size_; }
  [[nodiscard]] std::span<float> span() noexcept { return {data_.get(), size_}; }
  [[nodiscard]] std::span<const float> span() const noexcept { return {data_.get(), size_}; }
  float& operator[](std::size_t i) noexcept { return data_[i]; }
  const float& operator[](std::size_t i) const noexcept { return data_[i]; }
  void fill(float value) noexcept { std::fill(data_.get(), data_.get() + size_, value); }
  void swap(AlignedBuffer& other) noexcept {
    std::swap(data_, other.data_);
    std::swap(size_, other.size_);
  }

 private:
  static constexpr std::align_val_t kAlignment{64};
  struct Free {
    void operator()(float* pointer) const noexcept { ::operator delete(pointer, kAlignment); }
  };
  std::unique_ptr<float[], Free> data_;
  std::size_t size_ = 0;
};

}  // namespace lsre::models
