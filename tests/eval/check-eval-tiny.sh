#!/bin/sh
# `lsre eval --preset tiny` end to end: the tiny dataset made when missing, the
# committed model run over its test clips, every table in report.md and
# report.json, a Fig. 3-style PNG per scenario; then an empty split refused
# with the file named.
# Usage: check-eval-tiny.sh LSRE WORK_DIR
set -eu
lsre=$1 work=$2
rm -rf "$work" && mkdir -p "$work" && cd "$work"
fail() { echo "check-eval-tiny: $*" >&2; exit 1; }

"$lsre" eval --preset tiny --dataset data --out report > stdout.txt 2> stderr.txt || fail "eval failed: $(tail -5 stderr.txt)"
for table in "Table I: frame-wise" "Table II: event early warning" "Table III: false alarms" "Table IV: latency" \
             "Ablations" "Counterfactual rollouts"; do
  grep -q "^## $table" report/report.md || fail "no '$table' in report.md"
done
grep -Eq '^\| overall \| indist \| LSRE \| [0-9]+ \| \*\*[0-9.]+ %\*\*' report/report.md || fail "no overall LSRE row"
grep -Eq '^\| school bus \| fewshot \| VLM-Only \| 400 \|' report/report.md || fail "no few-shot teacher row"
grep -q '"model_sha256": "[0-9a-f]\{64\}"' report/report.json || fail "no model hash in report.json"
# Table III says how many of the normal drives alarm, and where along them.
grep -Eq '^\| LSRE \| [0-9]+ \| [0-9.]+ % \| [0-9]+ of [0-9]+ \| [0-9.]+ % \|' report/report.md || fail "no drive spread in Table III"
grep -Eq '^\| LSRE warning( \| [0-9.]+ %){10} \|$' report/report.md || fail "no tenths of the drives in Table III"
grep -q '"by_tenth_of_drive"' report/report.json || fail "no tenths in report.json"
grep -q '"frame_detection"' report/report.json && grep -q '"event_warning"' report/report.json || fail "report.json"
grep -q "^## Table I: frame-wise" stdout.txt || fail "the tables are not on stdout"
for scenario in emergency_vehicle construction_zone school_bus normal; do
  png=$(ls report/plots/${scenario}_*.png | head -1)
  [ -n "$png" ] || fail "no plot for $scenario"
  [ "$(head -c 8 "$png" | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] || fail "$png is not a PNG"
done

# An empty split is named (every clip in train: a clip in no split is refused on its own).
clips=$(for clip in data/*/meta.json; do printf '"%s", ' "$(basename "$(dirname "$clip")")"; done)
printf '{"train": [%s], "val": [], "test": []}\n' "${clips%, }" > data/splits.json
status=0
"$lsre" eval --dataset data --split val --out report2 --no-plots 2> refused.txt || status=$?
[ $status = 2 ] || fail "an empty split exits $status"
grep -q 'splits.json: the val split is empty' refused.txt || fail "$(cat refused.txt)"
echo "check-eval-tiny: ok"
