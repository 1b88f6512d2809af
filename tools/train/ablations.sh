#!/bin/sh
# The ablation table of the reference recipe: each change the paper's recipe
# did not have is taken out alone, a model trained from scratch without it
# (same seed, same steps), and every model scored on the test split by
# `lsre eval` (on val the false alarms would be the calibration's own: every
# model is calibrated there). Nothing is chosen from these figures. The
# paper's design (no semantic head, labels held, views unweighted, the
# 90-degree rig, one classifier) is one row too, and so is a change tried and not kept
# (overshooting over V_t's whole horizon). A change to calibration alone
# or to stage 2 (rollout-weight-1, one-classifier, val-rate-calibration,
# warning-1-percent) reuses the reference row's world
# model, which a fresh stage 1 with the same seed and options would repeat
# bit for bit. One classifier serves the state too, so it learns with the
# rollout's features weighing as much as the posterior ones (the recipe
# before the state classifier), not the preset's 10 times.
# Every row runs the preset's stage-1 steps unless --steps says otherwise:
# shorter runs do not rank the changes (at 800 steps of the paper preset the
# reference recipe's calibrated risk state found 6-14 % of the val hazards'
# unsafe frames).
#
# Usage: tools/train/ablations.sh [--preset P] [--steps N] LSRE DATASET OUT [VARIANT...]
#   --preset P  the training preset of every run (default paper)
#   --steps N   stage-1 steps of every run (default: the preset's)
#   LSRE        the lsre binary (build/tools/lsre)
#   DATASET     the labelled dataset of that preset (data/paper)
#   OUT         where each variant's model, eval report and ablations.md go
#   VARIANT     only these rows (default: all of them); a row already in OUT is kept
# The rig rows make and label a second dataset, DATASET-rig90, when missing.
set -eu
preset=paper steps=
while [ $# -gt 0 ]; do
  case $1 in
    --preset) preset=$2; shift 2 ;;
    --steps) steps=$2; shift 2 ;;
    *) break ;;
  esac
done
[ $# -ge 3 ] || { sed -n '/^# Usage/,/^# The rig/p' "$0" >&2; exit 2; }
lsre=$1 dataset=$2 out=$3
shift 3
variants=${*:-reference rollout-weight-1 one-classifier no-head no-overshoot overshoot-50 held-labels unweighted-views rig-90 paper-design val-rate-calibration warning-1-percent}
flags_of() {
  case $1 in
    reference) echo "" ;;
    rollout-weight-1) echo "--rollout-weight 1" ;;
    one-classifier) echo "--one-classifier --rollout-weight 1" ;;
    no-head) echo "--semantic-weight 0" ;;
    no-overshoot) echo "--overshoot 0" ;;
    overshoot-50) echo "--overshoot 50 --overshoot-stride 4" ;;
    held-labels) echo "--labels held" ;;
    unweighted-views) echo "--view-weights 1,1,1,1" ;;
    rig-90) echo "" ;;
    paper-design) echo "--semantic-weight 0 --labels held --view-weights 1,1,1,1 --one-classifier --rollout-weight 1" ;;
    val-rate-calibration) echo "--false-alarm-errors 0" ;;
    warning-1-percent) echo "--warning-false-alarm-rate 0.01" ;;
    *) echo "ablations: unknown variant $1" >&2; exit 2 ;;
  esac
}

dataset_of() {
  case $1 in
    rig-90 | paper-design)
      rig="$dataset-rig90"
      if [ ! -f "$rig/splits.json" ]; then
        "$lsre" sim dataset --preset "$preset" --fov 90,90,90,90 --out "$rig" >&2
        "$lsre" label --dataset "$rig" --teacher sim >&2
      fi
      echo "$rig" ;;
    *) echo "$dataset" ;;
  esac
}

for variant in $variants; do flags_of "$variant" > /dev/null; done
mkdir -p "$out"
for variant in $variants; do
  run="$out/$variant"
  [ -f "$run/eval/report.json" ] && continue
  data=$(dataset_of "$variant")
  stage1=""
  case $variant in
    rollout-weight-1 | one-classifier | val-rate-calibration | warning-1-percent)
      [ -f "$out/reference/model.safetensors" ] || { echo "ablations: $variant recalibrates the reference row's model: name reference before it" >&2; exit 2; }
      stage1="--world-model $out/reference/model.safetensors" ;;
  esac
  mkdir -p "$run"
  echo "ablations: $variant ($(flags_of "$variant")) on $data, ${steps:-the preset's} steps" >&2
  # shellcheck disable=SC2046,SC2086 # the flags are words
  "$lsre" train --preset "$preset" --dataset "$data" ${steps:+--steps "$steps"} --out "$run/model.safetensors" \
    $(flags_of "$variant") $stage1 > "$run/train.txt"
  "$lsre" eval --dataset "$data" --split test --model "$run/model.safetensors" --out "$run/eval" --no-plots \
    > "$run/eval.txt"
done

python3 - "$out" "${steps:-the preset's}" $variants <<'PYTHON'
import json, sys
out, steps, variants = sys.argv[1], sys.argv[2], sys.argv[3:]
what = {
    "reference": "the reference recipe",
    "no-head": "no semantic head (the paper's stage 1)",
    "no-overshoot": "semantic head on posterior features only",
    "overshoot-50": "overshooting 50 steps (V_t's horizon) from one start in 4, not 20 from each (tried, not kept)",
    "held-labels": "labels held over ten frames, not observed",
    "unweighted-views": "views weighted 1, 1, 1, 1",
    "rig-90": "the 90-degree rig",
    "paper-design": "the paper's design: no head, held labels, unweighted views, 90-degree rig, one classifier",
    "rollout-weight-1": "V_t's classifier with the rollout's features weighing as much as the posterior ones, not 10 times (the reference row's world model)",
    "one-classifier": "one classifier for the state and V_t, no state classifier (the reference row's world model)",
    "val-rate-calibration": "false-alarm targets for the val rate alone, not plus one standard error (the reference row's world model)",
    "warning-1-percent": "the warning calibrated for 1 % false alarms, not 2 % (the reference row's world model)",
}
def pct(x): return "—" if x is None else "%.1f %%" % (100 * x)
rows = []
for v in variants:
    try:
        r = json.load(open(f"{out}/{v}/eval/report.json"))
    except FileNotFoundError:
        continue
    frame = {(x["variant"], x["method"]): x for x in r["frame_detection"] if x["category"] == "overall"}
    indist = frame[("indist", "LSRE")]
    events = next(x for x in r["event_warning"] if x["method"] == "LSRE")["overall"]
    alarms = {x["method"]: x["false_alarm_rate"] for x in r["false_alarms"]["rows"]}
    fewshot = frame.get(("fewshot", "LSRE"), {}).get("accuracy")
    rows.append("| %s | %s | %s | %s | %s | %+.2f s | %s | %s |" % (
        what[v], pct(indist["accuracy"]), pct(indist["recall"]), pct(fewshot), pct(events["recall"]),
        events["mean_lead_s"],
        pct(alarms.get("LSRE")), pct(alarms.get("LSRE warning"))))
table = ["Ablations: every model trained from scratch with %s stage-1 steps (seed 1), scored on the test split" % steps,
         "(accuracy and recall in distribution; events by state or warning; false alarms on the 30 normal test drives).", "",
         "| model | accuracy | recall | few-shot accuracy | event recall | mean lead | false alarms (state) | false alarms (warning) |",
         "|---|---|---|---|---|---|---|---|"] + rows
open(f"{out}/ablations.md", "w").write("\n".join(table) + "\n")
print("\n".join(table))
PYTHON
