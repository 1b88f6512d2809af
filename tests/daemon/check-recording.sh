#!/bin/sh
# lsred's recorder end to end, as a fleet team uses it: the demo config
# replayed in real time with DDS on loopback; a recording requested over DDS
# (`lsre monitor --request-recording`) and one by SIGUSR1 are written with
# their reasons, and the FAULT when the clip's CAN log ends; `lsre inspect`
# accepts the recordings (the FAULT's frames without an ego state named) and
# refuses one with a missing image, naming it; `lsre label --config` labels
# the spool against the scripted VLM server on 127.0.0.1, leaving the key
# frames without an ego state unlabelled.
# Usage: check-recording.sh LSRE LSRED SERVER CONFIG_DIR WORK_DIR DDS_DOMAIN
set -eu
. "$(dirname "$0")/../label/scripted-vlm.sh"
lsre=$1 lsred=$2 server=$3 config_dir=$4 work=$5 domain=$6
rm -rf "$work" && mkdir -p "$work" && cd "$work" && work=$(pwd)
fail() { echo "check-recording: $*" >&2; exit 1; }

"$lsre" sim --scenario school_bus --seed 4 --out clips > /dev/null
clip=clips/school_bus_indist_0000
# The demo config, with the model's triggers off: the requests record, and the FAULT.
sed -e "s#\"\.\./models/#\"$config_dir/../models/#" -e "s#dbc = \"ego.dbc\"#dbc = \"$config_dir/ego.dbc\"#" \
    -e "s#cyclonedds_config = \"cyclonedds.xml\"#cyclonedds_config = \"$config_dir/cyclonedds.xml\"\ndomain = $domain#" \
    -e "s#spool = .*#spool = \"$work/spool\"\non_unsafe = false\ncaution_s = 0\ndisagreement_s = 0\nnear_zero_s = 0\nbefore_s = 2\nafter_s = 1#" \
    "$config_dir/demo.toml" > lsred.toml

"$lsred" --config lsred.toml --replay "$clip" 2> lsred.err &
pid=$!
trap 'kill $pid 2>/dev/null || true' EXIT
# Wait for a line of lsred's journal (at most 30 s).
wait_for() { for _ in $(seq 300); do grep -q "$1" lsred.err && return 0; sleep 0.1; done; fail "no '$1': $(cat lsred.err)"; }
wait_for 'ready:'
sleep 2.5  # more than before_s of ticks
"$lsre" monitor --domain "$domain" --cyclonedds-config "file://$config_dir/cyclonedds.xml" \
  --request-recording "driver pressed record" --timeout 10 > request.txt || fail "request: $(cat request.txt) $(cat lsred.err)"
wait_for 'recorder: wrote .*-external'
kill -USR1 $pid
wait_for 'recorder: wrote .*-fault'  # the clip's 10 s are over: its CAN log has ended
kill -INT $pid
wait $pid || fail "lsred exited $?: $(cat lsred.err)"
trap - EXIT

[ "$(ls spool | grep -c -- '-external$')" = 2 ] || fail "two external recordings expected: $(ls spool) $(cat lsred.err)"
[ "$(ls spool | grep -c -- '-fault$')" = 1 ] || fail "one FAULT recording expected: $(ls spool)"
first=spool/$(ls spool | grep -- '-external$' | head -1)
second=spool/$(ls spool | grep -- '-external$' | tail -1)
fault=spool/$(ls spool | grep -- '-fault$')
grep -q '"reason": "driver pressed record"' "$first/meta.json" || fail "the DDS request's reason: $(cat "$first/meta.json")"
grep -q '"reason": "SIGUSR1"' "$second/meta.json" || fail "the signal's reason: $(cat "$second/meta.json")"
grep -q '"frames": 31' "$first/meta.json" || fail "2 s before and 1 s after: $(grep frames "$first/meta.json")"

"$lsre" inspect "$first" > inspect.txt || fail "inspect refused a recording: $(cat inspect.txt)"
grep -q 'a clip from lsred, without ground truth' inspect.txt || fail "inspect: $(cat inspect.txt)"
grep -q 'reports    31 rows' inspect.txt || fail "inspect: $(cat inspect.txt)"
"$lsre" inspect "$fault" > inspect.txt || fail "inspect refused the FAULT recording: $(cat inspect.txt)"
grep -q 'no valid ego state at .* where lsred reported FAULT' inspect.txt || fail "inspect: $(cat inspect.txt)"
cp -r "$second" broken && rm broken/cam/left/000007.png
status=0
"$lsre" inspect broken > broken.txt 2>&1 || status=$?
[ $status = 1 ] || fail "a recording with a missing image: exit $status"
grep -q 'broken/cam/left: 30 images, but meta.json has 31 frames' broken.txt || fail "the refusal: $(cat broken.txt)"

start_scripted_vlm "$server" LSRE_RECORDING_VLM_KEY sk-recording "$config_dir"
"$lsre" label --config vlm.toml spool > label.txt 2>&1 || fail "label: $(cat label.txt)"
[ "$(wc -l < "$first/labels.csv")" = 32 ] || fail "labels.csv: $(wc -l < "$first/labels.csv") lines"
"$lsre" inspect "$first" > inspect.txt || fail "inspect after labelling: $(cat inspect.txt)"
grep -q 'labels.csv 31 of 31 frames labelled' inspect.txt || fail "inspect: $(cat inspect.txt)"
grep -q "$fault: .* key frames without a valid ego state (lsred reported FAULT) left unlabelled" label.txt ||
  fail "label on the FAULT recording: $(cat label.txt)"
tail -1 "$fault/labels.csv" | grep -Eq '^[0-9]+,[0-9.]+,,,,[01]$' || fail "the FAULT's last frame is labelled: $(tail -1 "$fault/labels.csv")"
# The recording `make run` leaves (the demo config as it is, replayed in lockstep):
# the change to UNSAFE, labelled as it is.
"$lsred" --config "$config_dir/demo.toml" --replay "$clip" --lockstep --no-dds --recordings "$work/demo" 2> demo.err ||
  fail "the demo: $(cat demo.err)"
# (named by its triggers: "-unsafe", or "-unsafe+disagreement" when g and V disagreed in the same window)
unsafe=$(ls -d demo/*-unsafe demo/*-unsafe+* 2> /dev/null | head -1)
[ -n "$unsafe" ] || fail "the demo left no recording of the change to UNSAFE: $(ls demo)"
"$lsre" label --config vlm.toml demo > demo-label.txt 2>&1 || fail "label the demo's recordings: $(cat demo-label.txt)"
"$lsre" inspect "$unsafe" > inspect.txt || fail "inspect the labelled demo recording: $(cat inspect.txt)"
grep -Eq 'labels.csv ([0-9]+) of \1 frames labelled' inspect.txt || fail "the demo recording's labels: $(cat inspect.txt)"

"$lsre" eval recordings spool --out scores > scores.txt || fail "eval recordings: $(cat scores.txt)"
grep -Eq "^\| $(basename "$first") \| external \| 31 \| 0 \| 31 \| [0-9.]+ % \|" scores.txt || fail "eval recordings: $(cat scores.txt)"
grep -q 'not scored here' scores.txt || fail "eval recordings says nothing of what it cannot score"
echo "check-recording: ok"
