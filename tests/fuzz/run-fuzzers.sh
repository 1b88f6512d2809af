#!/bin/sh
# Runs every harness built in BUILD_DIR (tests/fuzz/CMakeLists.txt): first
# each input of tests/fuzz/regressions/<harness>/ once (everything a run ever
# found, kept so that it stays fixed), then fuzzing for SECONDS from the
# project's own files as seeds, growing BUILD_DIR/corpus/<harness>/. Prints
# executions and coverage per harness; exits 1 when a harness finds a crash
# (its input is left in BUILD_DIR/artifacts/<harness>/, to add to regressions/).
# Usage: run-fuzzers.sh BUILD_DIR SECONDS [HARNESS...]  (default: every harness)
set -eu
build=$1
seconds=$2
shift 2
harnesses=${*:-dbc candump lsred_config vlm_config safetensors load_model labels_csv meta_json splits_json \
vlm_answer risk_frame risk_frame_receiver}
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)

# The project's own files each harness starts from, one folder per harness
# (libFuzzer takes folders).
seed_files() {
  case $1 in
    dbc) echo "$root"/config/*.dbc "$root"/tests/hal/dbc/*.dbc ;;
    lsred_config) echo "$root/config/lsred.toml $root/config/demo.toml $root/tests/inspect/typo.toml" ;;
    safetensors | load_model) echo "$root/tests/models/golden/golden_model.safetensors" ;;
    labels_csv) echo "$here"/seeds/labels_csv/* "$root/tests/inspect/labels.csv" ;;
    vlm_answer) echo "$here"/seeds/vlm_answer/* ;;
    vlm_config) echo "$root/config/vlm.toml" ;;
    meta_json) echo "$here"/seeds/meta_json/* ;;
    splits_json) echo "$here"/seeds/splits_json/* ;;
    risk_frame_receiver) echo "$here"/seeds/risk_frame_receiver/* ;;
    *) echo "" ;;
  esac
}
for harness in $harnesses; do
  [ "$harness" = candump ] && continue
  rm -rf "$build/seeds/$harness"
  mkdir -p "$build/seeds/$harness"
  for file in $(seed_files $harness); do cp "$file" "$build/seeds/$harness/"; done
done
# The candump harness reads one line: each line of the project's logs is a seed.
rm -rf "$build/seeds/candump"
mkdir -p "$build/seeds/candump"
cat "$root/tests/hal/candump/sample.log" "$root/tests/inspect/ego.log" |
  awk -v dir="$build/seeds/candump" '{ print > (dir "/line" NR) }'

status=0
# A model file is larger than any other input: the golden model is 66 KB.
max_length() { if [ "$1" = load_model ]; then echo 131072; else echo 65536; fi; }
for harness in $harnesses; do
  binary=$build/fuzz_$harness
  corpus=$build/corpus/$harness
  artifacts=$build/artifacts/$harness/
  mkdir -p "$corpus" "$artifacts"
  regressions=$here/regressions/$harness
  if [ -d "$regressions" ] && [ -n "$(ls -A "$regressions")" ]; then
    "$binary" -runs=1 "$regressions"/* > "$build/$harness.regressions.log" 2>&1 ||
      { tail -20 "$build/$harness.regressions.log"; echo "$harness: a regression input fails again"; status=1; }
  fi
  if "$binary" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len="$(max_length "$harness")" \
      -artifact_prefix="$artifacts" -print_final_stats=1 "$corpus" "$build/seeds/$harness" > "$build/$harness.log" 2>&1; then
    runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$build/$harness.log")
    coverage=$(grep -Eo 'cov: [0-9]+ ft: [0-9]+' "$build/$harness.log" | tail -1)
    printf '%-19s %10s executions in %s s, %s, corpus %s inputs\n' "$harness" "$runs" "$seconds" "$coverage" \
      "$(ls "$corpus" | wc -l)"
  else
    tail -30 "$build/$harness.log"
    echo "$harness: found a crash; its input is in $artifacts (add it to tests/fuzz/regressions/$harness/)"
    status=1
  fi
done
exit $status
