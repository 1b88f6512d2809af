// The packed frame cache of a training run: every view of every frame of the
// chosen clips, decoded once from PNG into one uint8 file
// (<dataset>/.lsre-cache/frames-<clip set>.u8), memory-mapped read-only.
// Its header holds a key over the clips' image files (paths, sizes,
// modification times), the view order and the image size; a cache whose key
// no longer matches is rebuilt, so a changed clip is never trained on stale.
// Beside the images it holds each clip's ego samples and labels in memory.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "lsre/dataset/clip.hpp"
#include "lsre/dataset/labels_csv.hpp"

namespace lsre::train {

struct CachedClip {
  std::string name;  ///< folder name inside the dataset
  dataset::ClipMeta meta;
  std::vector<dataset::EgoSample> ego;      ///< one per frame
  std::vector<dataset::FrameLabel> labels;  ///< one per frame
  std::size_t first_frame = 0;              ///< index of the clip's frame 0 in the cache
};

struct FrameCacheOptions {
  std::vector<std::string> views = {"front", "left", "right", "rear"};
  int image_size = 64;  ///< square; other sizes are area-resized, as Monitor's ViewResizer does
  std::string dbc_path;
  int threads = 2;  ///< decoding threads when (re)building
  /// Called while building with (frames done, frames in all).
  std::function<void(std::size_t, std::size_t)> on_progress;
};

/// The options for a model's views and image size.
[[nodiscard]] FrameCacheOptions frame_cache_options(const std::vector<std::string>& views, int image_size,
                                                    const std::string& dbc_path, int threads,
                                                    std::function<void(std::size_t, std::size_t)> on_progress);

class FrameCache {
 public:
  /// Opens or (re)builds the cache of `clips` of the dataset in `dataset_folder`.
  /// Throws std::runtime_error naming the clip or file that is missing or bad.
  FrameCache(const std::string& dataset_folder, const std::vector<std::string>& clips,
             const FrameCacheOptions& options);
  ~FrameCache();
  FrameCache(const FrameCache&) = delete;
  FrameCache& operator=(const FrameCache&) = delete;

  /// One frame: views in order, each rows x columns x RGB.
  [[nodiscard]] const std::uint8_t* frame(std::size_t index) const noexcept { return data_ + index * frame_bytes_; }
  [[nodiscard]] std::size_t frame_bytes() const noexcept { return frame_bytes_; }
  [[nodiscard]] std::size_t frame_count() const noexcept { return frame_count_; }
  [[nodiscard]] const std::vector<CachedClip>& clips() const noexcept { return clips_; }
  /// Whether opening it decoded the images (no valid cache was there).
  [[nodiscard]] bool rebuilt() const noexcept { return rebuilt_; }
  /// Hex key over the images, the labels and the ego logs: the model file's data_hash.
  [[nodiscard]] const std::string& data_hash() const noexcept { return data_hash_; }
  [[nodiscard]] const std::string& path() const noexcept { return path_; }

 private:
  void build(const FrameCacheOptions& options, std::uint64_t key);
  bool map_if_valid(std::uint64_t key);

  std::vector<CachedClip> clips_;
  std::string path_;
  std::size_t frame_bytes_ = 0;
  std::size_t frame_count_ = 0;
  const std::uint8_t* data_ = nullptr;
  void* mapping_ = nullptr;
  std::size_t mapping_bytes_ = 0;
  bool rebuilt_ = false;
  std::string data_hash_;
};

}  // namespace lsre::train
