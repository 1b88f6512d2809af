// CpuEngine: the LSRE model on the CPU with Eigen, for batch 1 (one vehicle)
// and small batches (counterfactual rollouts). Every buffer, weights included,
// is carved from one FixedArena when the model is loaded; the stage functions
// below allocate nothing, lock nothing and throw nothing.
//
// Layouts (plain float arrays, ggml-style):
//   conv activations  channel-last [view][row][column][channel], all views
//                     in one buffer and one kernel call per layer;
//   batched vectors   column-major [size][batch]: column b is sample b.
// A step uses no Eigen GEMM (whose blocking buffers would need the heap or a
// large stack): convs run on ChannelLastConv, single columns on Eigen's GEMV,
// batches on PackedLinear.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>

#include "lsre/models/model_file.hpp"
#include "lsre/rt/fixed_arena.hpp"

namespace lsre::models {

class CpuEngine {
 public:
  /// Copies `model`'s weights into the engine; `max_batch` (at most 9) bounds
  /// the rollout batch (1 + the number of counterfactual plans). Throws
  /// std::invalid_argument above 9.
  explicit CpuEngine(const Model& model, int max_batch = 1);
  CpuEngine(const CpuEngine&) = delete;
  CpuEngine& operator=(const CpuEngine&) = delete;
  ~CpuEngine();

  [[nodiscard]] const ModelMetadata& metadata() const noexcept { return metadata_; }
  [[nodiscard]] const ModelArchitecture& architecture() const noexcept { return metadata_.architecture; }
  [[nodiscard]] int max_batch() const noexcept { return max_batch_; }
  /// Memory of weights and buffers, and how much of it the kernel backs with
  /// huge pages (reads /proc/self/smaps: for logs and benchmarks).
  [[nodiscard]] std::size_t arena_bytes() const noexcept { return arena_.capacity(); }
  [[nodiscard]] std::size_t huge_page_bytes() const { return arena_.huge_page_bytes(); }

  /// Observation embedding. `views`: one image_size x image_size RGB uint8
  /// image (rows of interleaved R, G, B) per view, in the model's view order;
  /// `ego_normalised`: ego_dim values. Writes `embed` (embed values).
  void encode(std::span<const std::uint8_t* const> views, const float* ego_normalised, float* embed) noexcept;

  // The stages below take 1 <= batch <= max_batch(): batches run on the packed
  // weights, which exist only when max_batch() > 1.

  /// h_out = GRU(ELU(input([z, action])), h) for `batch` columns.
  void transition(const float* h, const float* z, const float* action_normalised, float* h_out, int batch) noexcept;

  /// Prior mean (and std when `std_out` is not null) from h, for `batch` columns.
  void prior(const float* h, float* mean_out, float* std_out, int batch) noexcept;

  /// Posterior mean (and std when `std_out` is not null) from one h and embedding.
  void posterior(const float* h, const float* embed, float* mean_out, float* std_out) noexcept;

  /// Margin g([h, z]) of the classifier V_t's rollout uses, for `batch` columns.
  void margin(const float* h, const float* z, float* g_out, int batch) noexcept;

  /// The risk state's margin g_t of one posterior state: the state
  /// classifier's where the model has one, else margin()'s.
  void state_margin(const float* h, const float* z, float* g_out) noexcept;

  /// (raw - mean) / std for the ego state and the action.
  void normalise_ego(const float* raw, float* out) const noexcept;
  void normalise_action(const float* raw, float* out) const noexcept;

 private:
  struct Weights;
  struct Buffers;

  /// The state classifier's layers when `for_state` and the model has them, else the classifier's.
  void run_classifier(bool for_state, const float* h, const float* z, float* g_out, int batch) noexcept;

  ModelMetadata metadata_;
  int max_batch_;
  rt::FixedArena arena_;
  std::unique_ptr<Weights> weights_;
  std::unique_ptr<Buffers> buffers_;
};

}  // namespace lsre::models
