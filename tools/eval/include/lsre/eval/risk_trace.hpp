// The data behind the Fig. 3-style plots: one clip's V_t, g_t, flags and
// ground truth per frame as CSV, and an entry in plots.json with the band, the
// event and the detection time, which tools/eval/plot_risk.py draws.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "lsre/eval/clip_evaluation.hpp"
#include "lsre/models/model_metadata.hpp"

namespace lsre::eval {

/// Writes t_s,gt_unsafe,margin,value,signal,flagged. Throws naming the file on failure.
void write_risk_trace_csv(const std::string& path, const ClipResult& clip, const models::ModelMetadata& model);

/// The plots.json entry for `clip`, whose trace is at `csv_path`.
[[nodiscard]] nlohmann::json plot_entry(const ClipResult& clip, const models::ModelMetadata& model,
                                        const std::string& csv_path, double lead_window_s);

}  // namespace lsre::eval
