#!/bin/sh
# Sharded runs as a cluster job runs them: three concurrent processes per
# step, each its own shard, against one process doing the whole job.
#   lsre sim dataset --preset tiny: the same files, byte for byte;
#   lsre label: the same labels.csv and teacher.json, byte for byte, with
#     one shard killed part-way and rerun alone;
#   lsre eval + lsre eval merge: the same report.json (but for what is
#     measured: the wall time and the step times) and plots.json, with one shard killed and rerun; a merge with
#     a shard missing or given twice is refused naming it;
#   lsre eval --all-traces: a trace for every clip of the split.
# Usage: check-shards.sh LSRE WORK_DIR
set -eu
lsre=$1 work=$2
rm -rf "$work" && mkdir -p "$work" && cd "$work"
fail() { echo "check-shards: $*" >&2; exit 1; }

# Runs "$@ --shard I/3" for I = 0, 1, 2 at once; fails if any of them fails.
three_shards() {
  pids=""
  for index in 0 1 2; do
    "$@" --shard "$index/3" > "shard$index.txt" 2>&1 &
    pids="$pids $!"
  done
  for pid in $pids; do wait "$pid" || fail "a shard of '$*' failed: $(cat shard*.txt | tail -5)"; done
}

# Runs "$@", kills it (SIGKILL) once its progress line shows a first clip
# done, then reruns it to the end. Sets killed_running=1 when the kill hit it
# still running.
killed_and_rerun() {
  "$@" > killed.txt 2>&1 &
  pid=$!
  tries=0
  while [ $tries -lt 400 ] && ! tr '\r' '\n' < killed.txt | grep -Eq '\] [1-9][0-9]*[.]0/'; do
    sleep 0.02
    tries=$((tries + 1))
  done
  killed_running=0
  if kill -9 "$pid" 2> /dev/null; then killed_running=1; fi
  wait "$pid" 2> /dev/null || true
  "$@" > rerun.txt 2>&1 || fail "the rerun of '$*' failed: $(tail -5 rerun.txt)"
}

# --- lsre sim dataset
"$lsre" sim dataset --preset tiny --out whole > /dev/null || fail "sim dataset"
three_shards "$lsre" sim dataset --preset tiny --out sharded
diff -r whole sharded > /dev/null || fail "the sharded dataset differs: $(diff -rq whole sharded | head -3)"
clips=$(ls whole | grep -c _0)
owned=$(cat shard0.txt shard1.txt shard2.txt | sed -n 's/^dataset tiny, shard [0-9]\/3: \([0-9]*\) clips.*/\1/p' |
        awk '{ n += $1 } END { print n }')
[ "$owned" = "$clips" ] || fail "the shards made $owned clips, the dataset has $clips"

# --- lsre label (the sim dataset labels itself; labelling again with another seed changes the labels)
"$lsre" label --dataset whole --teacher-seed 3 > /dev/null 2>&1 || fail "label"
killed_and_rerun "$lsre" label --dataset sharded --teacher-seed 3 --shard 1/3  # killed part-way, rerun alone
three_shards "$lsre" label --dataset sharded --teacher-seed 3
diff -r whole sharded > /dev/null || fail "the sharded labels differ: $(diff -rq whole sharded | head -3)"
grep -q '"seed": 3' sharded/teacher.json || fail "teacher.json was not written by shard 0"

# --- lsre eval and lsre eval merge (each shard in its own folder)
"$lsre" eval --dataset sharded --threads 1 --no-plots --all-traces --out eval_whole > /dev/null || fail "eval"
pids=""
for index in 0 1 2; do
  "$lsre" eval --dataset sharded --threads 1 --no-plots --shard "$index/3" --out "eval_shard$index" \
    > "eval$index.txt" 2>&1 &
  pids="$pids $!"
done
for pid in $pids; do wait "$pid" || fail "an eval shard failed: $(tail -3 eval*.txt)"; done
rm -rf eval_shard0  # shard 0 again: killed part-way, then rerun alone
killed_and_rerun "$lsre" eval --dataset sharded --threads 1 --no-plots --shard 0/3 --out eval_shard0
[ $killed_running = 1 ] || fail "the eval shard ended before it could be killed"
"$lsre" eval merge eval_shard0 eval_shard1 eval_shard2 --out eval_merged --no-plots > /dev/null || fail "merge"
python3 - << 'EOF' || fail "the merged report differs from the single run's"
import json, sys
def report(folder):
    r = json.load(open(folder + "/report.json"))
    del r["header"]["seconds"]  # measured: differs from run to run, as the step times do
    for measured in ("median_ms", "p95_ms", "p99_ms"): del r["latency"][measured]
    return r
def plots(folder):
    entries = json.load(open(folder + "/plots.json"))
    for entry in entries:
        assert entry["csv"] == folder + "/traces/" + entry["csv"].split("/")[-1], entry["csv"]
        entry["csv"] = entry["csv"].split("/")[-1]
    return entries
whole, merged = report("eval_whole"), report("eval_merged")
if whole != merged:
    for key in whole:
        if whole[key] != merged.get(key): print("differs:", key, file=sys.stderr)
    sys.exit(1)
if plots("eval_whole") != plots("eval_merged"): sys.exit("plots.json differs")
if len(plots("eval_whole")) != 7: sys.exit("expected 7 plotted clips")
EOF
for trace in eval_merged/traces/*.csv; do
  cmp -s "$trace" "eval_whole/traces/$(basename "$trace")" || fail "$trace differs from the single run's"
done
# --all-traces: a trace for every test clip, a row for each of its frames.
python3 - << 'EOF' || fail "--all-traces did not write every clip's trace"
import json, os, sys
test = json.load(open("sharded/splits.json"))["test"]
traces = sorted(os.listdir("eval_whole/traces"))
if traces != sorted(clip + ".csv" for clip in test): sys.exit("traces %s, test clips %s" % (traces, test))
for clip in test:
    rows = len(open("eval_whole/traces/%s.csv" % clip).read().splitlines()) - 1
    frames = json.load(open("sharded/%s/meta.json" % clip))["frames"]
    if rows != frames: sys.exit("%s: %d rows, %d frames" % (clip, rows, frames))
EOF

# A merge refuses a shard missing or given twice, naming it.
status=0
"$lsre" eval merge eval_shard0 eval_shard1 --out refused 2> refused.txt || status=$?
[ $status = 2 ] && grep -q 'shard 2/3 is missing' refused.txt || fail "a missing shard: $status $(cat refused.txt)"
status=0
"$lsre" eval merge eval_shard0 eval_shard0 eval_shard1 eval_shard2 --out refused 2> refused.txt || status=$?
[ $status = 2 ] && grep -q 'shard 0/3 is given twice' refused.txt || fail "a shard twice: $status $(cat refused.txt)"
echo "check-shards: ok"
