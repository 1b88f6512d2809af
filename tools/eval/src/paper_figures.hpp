// The paper's own figures (Tables I-IV of the LSRE paper, arXiv 2512.24712),
// printed next to ours. Private to tools/eval.
#pragma once

#include <nlohmann/json.hpp>

namespace lsre::eval {

/// {"frame_detection": {"<category>/<variant>/<method>": [accuracy, recall]}, "events": ..., ...}
[[nodiscard]] nlohmann::json paper_figures();

}  // namespace lsre::eval
