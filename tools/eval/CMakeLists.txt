# tools/eval: `lsre eval`: the paper's metrics, one clip through the
# model, its ablations and the baselines, the report as JSON and Markdown, and
# the data of the Fig. 3-style plots (drawn by plot_risk.py with matplotlib).
find_package(nlohmann_json 3 REQUIRED)
add_library(lsre_eval
  src/clip_evaluation.cpp
  src/evaluation_run.cpp
  src/evaluation_shard.cpp
  src/evaluation_tally.cpp
  src/metrics.cpp
  src/paper_figures.cpp
  src/recording_score.cpp
  src/report.cpp
  src/report_markdown.cpp
  src/risk_trace.cpp)
add_library(lsre::eval ALIAS lsre_eval)
target_include_directories(lsre_eval PUBLIC include)
target_link_libraries(lsre_eval PUBLIC lsre::dataset lsre::label lsre::models nlohmann_json::nlohmann_json
  PRIVATE lsre::sim lsre::hal_camera lsre::project_flags)
