// FrameCache (see frame_cache.hpp).
#include "lsre/train/frame_cache.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>

#include "lsre/dataset/parallel_run.hpp"
#include "lsre/dataset/stable_hash.hpp"
#include "lsre/hal/rgb_image.hpp"

namespace lsre::train {
namespace {

namespace fs = std::filesystem;

constexpr char kMagic[8] = {'L', 'S', 'R', 'E', 'F', 'C', '0', '1'};

/// The file starts with this, padded to 64 bytes so the frames stay aligned.
struct CacheHeader {
  char magic[8];
  std::uint64_t key;
  std::uint64_t frame_count;
  std::uint64_t frame_bytes;
};
constexpr std::size_t kHeaderBytes = 64;

/// Size and modification time of `path`, named relative to `root` so that
/// however the dataset folder is spelt, the key is the same.
void hash_file_identity(dataset::StableHash& hash, const std::string& path, const fs::path& root) {
  struct stat status {};
  if (::stat(path.c_str(), &status) != 0) throw std::runtime_error(path + ": missing (" + std::strerror(errno) + ")");
  hash.add(fs::path(path).lexically_relative(root).string());
  hash.add(static_cast<std::uint64_t>(status.st_size));
  hash.add(static_cast<std::uint64_t>(status.st_mtim.tv_sec) * 1'000'000'000ULL +
           static_cast<std::uint64_t>(status.st_mtim.tv_nsec));
}

void hash_file_contents(dataset::StableHash& hash, const std::string& path) {
  std::ifstream stream(path, std::ios::binary);
  if (!stream) throw std::runtime_error(path + ": cannot open");
  std::ostringstream bytes;
  bytes << stream.rdbuf();
  hash.add(bytes.str());
}

void decode_view(const std::string& path, int size, std::uint8_t* out) {
  hal::RgbImage image = hal::read_rgb_image(path);  // as lsred's replay camera decodes it
  cv::Mat rgb(image.height, image.width, CV_8UC3, image.pixels.data());
  cv::Mat cached(size, size, CV_8UC3, out);
  if (image.width == size && image.height == size) {
    rgb.copyTo(cached);
  } else {
    cv::resize(rgb, cached, cv::Size(size, size), 0.0, 0.0, cv::INTER_AREA);
  }
}

}  // namespace

FrameCache::FrameCache(const std::string& dataset_folder, const std::vector<std::string>& clips,
                       const FrameCacheOptions& options) {
  if (clips.empty()) throw std::runtime_error(dataset_folder + ": no clips to train on");
  const std::size_t view_bytes = static_cast<std::size_t>(options.image_size) * options.image_size * 3;
  frame_bytes_ = view_bytes * options.views.size();
  dataset::StableHash images, set, everything;
  images.add(std::string("lsre frame cache 1"));
  images.add(static_cast<std::uint64_t>(options.image_size));
  for (const std::string& view : options.views) images.add(view);
  for (const std::string& name : clips) {
    CachedClip clip;
    clip.name = name;
    const std::string folder = (fs::path(dataset_folder) / name).string();
    clip.meta = dataset::load_clip_meta(folder);
    for (const std::string& view : options.views) {
      if (std::find(clip.meta.views.begin(), clip.meta.views.end(), view) == clip.meta.views.end()) {
        throw std::runtime_error(folder + "/meta.json: has no camera \"" + view + "\" (the model's views)");
      }
    }
    clip.labels = dataset::read_labels_csv((fs::path(folder) / "labels.csv").string());
    if (static_cast<int>(clip.labels.size()) != clip.meta.frames) {
      throw std::runtime_error(folder + "/labels.csv: " + std::to_string(clip.labels.size()) +
                               " frames, meta.json says " + std::to_string(clip.meta.frames));
    }
    clip.ego = dataset::read_clip_ego(clip.meta, options.dbc_path);
    clip.first_frame = frame_count_;
    frame_count_ += static_cast<std::size_t>(clip.meta.frames);
    set.add(name);
    images.add(name);
    for (int frame = 0; frame < clip.meta.frames; ++frame) {
      for (const std::string& view : options.views) {
        hash_file_identity(images, dataset::view_image_path(folder, view, frame), dataset_folder);
      }
    }
    hash_file_contents(everything, (fs::path(folder) / "labels.csv").string());
    hash_file_contents(everything, (fs::path(folder) / "can.log").string());
    clips_.push_back(std::move(clip));
  }
  hash_file_contents(everything, options.dbc_path);
  everything.add(images.value());
  data_hash_ = everything.hex();
  const fs::path cache_folder = fs::path(dataset_folder) / ".lsre-cache";
  fs::create_directories(cache_folder);
  set.add(static_cast<std::uint64_t>(options.image_size));
  for (const std::string& view : options.views) set.add(view);
  path_ = (cache_folder / ("frames-" + set.hex() + ".u8")).string();
  if (!map_if_valid(images.value())) {
    build(options, images.value());
    rebuilt_ = true;
    if (!map_if_valid(images.value())) throw std::runtime_error(path_ + ": the cache just written does not read back");
  }
}

FrameCache::~FrameCache() {
  if (mapping_ != nullptr) ::munmap(mapping_, mapping_bytes_);
}

bool FrameCache::map_if_valid(std::uint64_t key) {
  const int fd = ::open(path_.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  CacheHeader header{};
  const bool header_read = ::pread(fd, &header, sizeof(header), 0) == static_cast<ssize_t>(sizeof(header));
  const std::size_t bytes = kHeaderBytes + frame_count_ * frame_bytes_;
  struct stat status {};
  const bool valid = header_read && std::memcmp(header.magic, kMagic, sizeof(kMagic)) == 0 && header.key == key &&
                     header.frame_count == frame_count_ && header.frame_bytes == frame_bytes_ &&
                     ::fstat(fd, &status) == 0 && static_cast<std::size_t>(status.st_size) == bytes;
  if (valid) {
    void* mapping = ::mmap(nullptr, bytes, PROT_READ, MAP_SHARED, fd, 0);
    if (mapping != MAP_FAILED) {
      mapping_ = mapping;
      mapping_bytes_ = bytes;
      data_ = static_cast<const std::uint8_t*>(mapping) + kHeaderBytes;
    }
  }
  ::close(fd);
  return data_ != nullptr;
}

void FrameCache::build(const FrameCacheOptions& options, std::uint64_t key) {
  const std::string partial = path_ + "." + std::to_string(::getpid()) + ".partial";
  const int fd = ::open(partial.c_str(), O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error(partial + ": cannot create (" + std::strerror(errno) + ")");
  const std::size_t bytes = kHeaderBytes + frame_count_ * frame_bytes_;
  // Reserve the blocks now: a full disk is an error here, not a SIGBUS while writing through the mapping.
  if (const int error = ::posix_fallocate(fd, 0, static_cast<off_t>(bytes)); error != 0) {
    ::close(fd);
    std::filesystem::remove(partial);
    throw std::runtime_error(partial + ": cannot reserve " + std::to_string(bytes) + " bytes (" + std::strerror(error) +
                             ")");
  }
  void* mapping = ::mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  ::close(fd);
  if (mapping == MAP_FAILED) throw std::runtime_error(partial + ": cannot map (" + std::strerror(errno) + ")");
  auto* out = static_cast<std::uint8_t*>(mapping) + kHeaderBytes;
  const std::size_t view_bytes = frame_bytes_ / options.views.size();
  std::atomic<std::size_t> frames_done{0};
  std::string failure;
  bool failed = false;
  try {
    dataset::ParallelRun run;
    run.threads = options.threads;
    // Progress is reported from this thread only: the callback need not be thread-safe.
    run.on_progress = [&](std::size_t) {
      if (options.on_progress) options.on_progress(frames_done.load(), frame_count_);
    };
    dataset::run_in_parallel(clips_.size(), run, [&](std::size_t) -> dataset::ParallelItem {
      return [&](std::size_t index) {
        const CachedClip& clip = clips_[index];
        for (int frame = 0; frame < clip.meta.frames; ++frame) {
          std::uint8_t* slot = out + (clip.first_frame + static_cast<std::size_t>(frame)) * frame_bytes_;
          for (std::size_t view = 0; view < options.views.size(); ++view) {
            decode_view(dataset::view_image_path(clip.meta.folder, options.views[view], frame), options.image_size,
                        slot + view * view_bytes);
          }
        }
        frames_done += static_cast<std::size_t>(clip.meta.frames);
      };
    });
  } catch (const std::exception& error) {
    failure = error.what();  // the partial file is removed below, once the mapping is gone
    failed = true;
  }
  CacheHeader header{};
  std::memcpy(header.magic, kMagic, sizeof(kMagic));
  header.key = key;
  header.frame_count = frame_count_;
  header.frame_bytes = frame_bytes_;
  std::memcpy(mapping, &header, sizeof(header));
  const bool synced = ::msync(mapping, bytes, MS_SYNC) == 0;
  ::munmap(mapping, bytes);
  if (failed || !synced) {
    std::filesystem::remove(partial);
    throw std::runtime_error(failed ? failure : partial + ": cannot write");
  }
  if (options.on_progress) options.on_progress(frame_count_, frame_count_);
  std::filesystem::rename(partial, path_);
}

FrameCacheOptions frame_cache_options(const std::vector<std::string>& views, int image_size,
                                     const std::string& dbc_path, int threads,
                                     std::function<void(std::size_t, std::size_t)> on_progress) {
  FrameCacheOptions options;
  options.views = views;
  options.image_size = image_size;
  options.dbc_path = dbc_path;
  options.threads = threads;
  options.on_progress = std::move(on_progress);
  return options;
}

}  // namespace lsre::train
