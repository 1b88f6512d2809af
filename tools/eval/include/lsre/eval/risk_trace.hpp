// The data behind the Fig. 3-style plots: one clip's V_t, g_t, the state's
// signal, the state and the warning, and the ground truth per frame as CSV,
// and an entry in plots.json with both bands, the event, where the warning
// that reaches it starts and the detection time, which
// tools/eval/plot_risk.py draws.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "lsre/eval/clip_evaluation.hpp"
#include "lsre/models/model_metadata.hpp"

namespace lsre::eval {

/// Writes t_s,gt_unsafe,margin,value,state_signal,flagged,warning. Throws naming the file on failure.
void write_risk_trace_csv(const std::string& path, const ClipResult& clip);

/// The plots.json entry for `clip`, whose trace is at `csv_path`.
[[nodiscard]] nlohmann::json plot_entry(const ClipResult& clip, const models::ModelMetadata& model,
                                        const std::string& csv_path, double lead_window_s);

}  // namespace lsre::eval
