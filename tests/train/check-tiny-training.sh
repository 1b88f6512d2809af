#!/bin/sh
# The tiny preset end to end, as a user runs it: simulate, label with the
# emulated teacher, train, inspect. Passes when stage 1 at least halves its
# loss, the classifier's val accuracy against the ground truth beats
# Always-Safe by 5 points, and the model file carries its calibration. Then
# tools/train/ablations.sh on the same data, four rows of 4 steps each: its
# table holds them, the held-labels run read its labels held, and the
# one-classifier row has no state classifier where the reference has one. Last,
# lsred's recordings join the train split: lsred replays two of the clips in
# lockstep with the model just trained, its recorder keeps each warm-up's
# CAUTION (a trigger of 0.3 s), one recording gets teacher labels (written
# here as a labeller would), and `lsre train --recordings` takes that one and
# says why it leaves the other out (and its calibration takes
# --false-alarm-errors and --warning-false-alarm-rate).
# Usage: check-tiny-training.sh LSRE WORK_FOLDER
set -eu
lsre=$1
work=$2
rm -rf "$work"
"$lsre" sim dataset --preset tiny --out "$work/data" > /dev/null 2>&1
"$lsre" label --dataset "$work/data" > /dev/null 2>&1
"$lsre" train --dataset "$work/data" --preset tiny --out "$work/model.safetensors" > "$work/summary.txt" 2> "$work/progress.txt"
cat "$work/summary.txt"
grep -Eq 'steps  ETA [0-9]+ s  step [0-9]+ loss' "$work/progress.txt" || { echo "no progress line"; exit 1; }
# stage 1: 150 steps, 440 frames/s, 43 s; loss 1050.1 -> 203.5 (...)
first=$(sed -n 's/^stage 1: .* loss \([0-9.]*\) -> \([0-9.]*\) .*/\1/p' "$work/summary.txt")
last=$(sed -n 's/^stage 1: .* loss \([0-9.]*\) -> \([0-9.]*\) .*/\2/p' "$work/summary.txt")
# stage 2: ... 93.4 % / 78.2 % against the truth (Always-Safe 83.0 %)
accuracy=$(sed -n 's/^stage 2: .*, \([0-9.]*\) % \/ [0-9.]* % against the truth (Always-Safe \([0-9.]*\) %)/\1/p' "$work/summary.txt")
always_safe=$(sed -n 's/^stage 2: .*, \([0-9.]*\) % \/ [0-9.]* % against the truth (Always-Safe \([0-9.]*\) %)/\2/p' "$work/summary.txt")
echo "loss $first -> $last; val accuracy $accuracy % against Always-Safe $always_safe %"
awk -v f="$first" -v l="$last" 'BEGIN { exit !(f > 0 && l < f / 2) }' || { echo "stage 1 did not halve its loss"; exit 1; }
awk -v a="$accuracy" -v s="$always_safe" 'BEGIN { exit !(a > s + 5) }' || { echo "classifier not clearly above Always-Safe"; exit 1; }
"$lsre" inspect "$work/model.safetensors" > "$work/inspect.txt"
grep -q '"theta_low"' "$work/inspect.txt" && grep -q '"data_hash": "[0-9a-f]\{16\}"' "$work/inspect.txt" ||
  { echo "the model's metadata lacks its calibration or data hash"; exit 1; }
# The revision the binary was built from (at build time, not at cmake's last run).
revision=$(git -C "$(dirname "$0")" rev-parse --short=12 HEAD 2> /dev/null || echo unknown)
grep -q "\"source_revision\": \"$revision" "$work/inspect.txt" ||
  { grep source_revision "$work/inspect.txt"; echo "the model does not record revision $revision"; exit 1; }

sh "$(dirname "$0")/../../tools/train/ablations.sh" --preset tiny --steps 4 "$lsre" "$work/data" "$work/ablations" \
  reference held-labels one-classifier val-rate-calibration > "$work/ablations.txt" 2>&1 || { tail -5 "$work/ablations.txt"; exit 1; }
rows=$(grep -Ec '^\| (the reference recipe|labels held over ten frames, not observed|one classifier for the state and V_t.*|false-alarm targets for the val rate alone.*) \| [0-9.]+ % \|' \
  "$work/ablations/ablations.md")
[ "$rows" = 4 ] || { cat "$work/ablations/ablations.md"; echo "the ablation table lacks a row"; exit 1; }
grep -q '"state_classifier": null' "$work/ablations/one-classifier/model.safetensors.report.json" &&
  grep -q '"state_classifier": {' "$work/ablations/reference/model.safetensors.report.json" ||
  { echo "the one-classifier row has a state classifier, or the reference none"; exit 1; }
grep -q '"labels": "held"' "$work/ablations/held-labels/model.safetensors.report.json" &&
  grep -q '"labels": "observed"' "$work/ablations/reference/model.safetensors.report.json" ||
  { echo "the ablation runs did not read their labels as asked"; exit 1; }
grep -q "\"world_model_from\": \".*/ablations/reference/model.safetensors\"" \
  "$work/ablations/val-rate-calibration/model.safetensors.report.json" &&
  grep -Eq '"false_alarm_standard_errors": 0(\.0)?,?$' "$work/ablations/val-rate-calibration/model.safetensors.report.json" ||
  { echo "the calibration row did not recalibrate the reference row's world model at the val rate"; exit 1; }

config_dir=$(cd "$(dirname "$0")/../../config" && pwd)
lsred=$(dirname "$lsre")/../daemon/lsred
{
  printf '[model]\npath = "%s"\nengine = "cpu"\n' "$(pwd)/$work/model.safetensors"
  for view in front left right rear; do
    printf '[cameras.%s]\nsource = "replay:unset"\nwidth = 64\nheight = 64\n' "$view"
  done
  printf '[can]\ninterface = "replay:unset"\ndbc = "%s/ego.dbc"\n' "$config_dir"
  printf '[realtime]\nlock_memory = false\ntick_priority = 0\nheap_reserve_mb = 0\n[watchdog]\nsystemd = false\n'
  printf '[recorder]\nenabled = true\nspool = "%s"\nbefore_s = 0\nafter_s = 2\n' "$(pwd)/$work/spool"
  printf 'on_unsafe = false\non_fault = false\ncaution_s = 0.3\ndisagreement_s = 0\nnear_zero_s = 0\n'
} > "$work/lsred.toml"
for clip in normal_indist_0000 normal_indist_0001; do
  "$lsred" --config "$work/lsred.toml" --replay "$work/data/$clip" --lockstep --no-dds 2> "$work/lsred.txt" ||
    { cat "$work/lsred.txt"; exit 1; }
done
labelled=$(ls -d "$work"/spool/*-long_caution | head -1)
[ "$(ls -d "$work"/spool/*-long_caution | wc -l)" = 2 ] || { ls "$work/spool"; echo "two recordings expected"; exit 1; }
awk 'BEGIN { print "frame,t_s,gt_unsafe,teacher_unsafe,teacher_conf,key_frame"; for (f = 0; f < 21; f++)
  printf "%d,%.3f,,0,0.900,%d\n", f, f / 10, f % 10 == 0 }' > "$labelled/labels.csv"
"$lsre" train --dataset "$work/data" --preset tiny --recordings "$work/spool" --world-model "$work/model.safetensors" \
  --epochs 1 --false-alarm-errors 2 --warning-false-alarm-rate 0.03 --out "$work/with-recordings.safetensors" > "$work/recordings.txt" 2>&1 ||
  { cat "$work/recordings.txt"; exit 1; }
grep -q 'lsre train: 1 recordings (21 frames, 21 with a teacher label) join the train split' "$work/recordings.txt" &&
  grep -q "left out: not labelled yet" "$work/recordings.txt" ||
  { cat "$work/recordings.txt"; echo "the recordings were not chosen as they should be"; exit 1; }
grep -q '"train": 21' "$work/with-recordings.safetensors.report.json" ||
  { grep -A3 '"clips"' "$work/with-recordings.safetensors.report.json"; echo "the recording is not in the train split"; exit 1; }
grep -Eq '"false_alarm_standard_errors": 2(\.0)?,?$' "$work/with-recordings.safetensors.report.json" ||
  { echo "calibration did not take --false-alarm-errors"; exit 1; }
grep -Eq '"target_false_alarm_rate": 0\.03,?$' "$work/with-recordings.safetensors.report.json" ||
  { echo "calibration did not take --warning-false-alarm-rate"; exit 1; }
rm -rf "$work"
