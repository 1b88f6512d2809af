#!/bin/sh
# `lsre label --config` end to end against scripted-vlm-server on 127.0.0.1:
# three clips labelled with at most max_in_flight requests at once, labels
# propagated from the answers, the key in no file or output; a rerun answered
# from the cache with no request; Ctrl-C stops a run (exit 130) and the same
# command resumes it without asking again what was answered.
# Usage: check-vlm-labelling.sh LSRE SERVER CONFIG_DIR WORK_DIR
set -eu
. "$(dirname "$0")/scripted-vlm.sh"
lsre=$1 server=$2 config_dir=$3 work=$4
rm -rf "$work" && mkdir -p "$work" && cd "$work"
fail() { echo "check-vlm-labelling: $*" >&2; exit 1; }
report() { sed -n "s/.*\"$1\":\([0-9]*\).*/\1/p" server.json; }

"$lsre" sim --scenario school_bus --clips 3 --duration 3 --size 16 --out clips > /dev/null
start_scripted_vlm "$server" LSRE_E2E_VLM_KEY sk-e2e-secret "$config_dir" --delay 0.5
printf 'max_in_flight = 2\nbackoff_initial_s = 0.01\n' >> vlm.toml

"$lsre" label --config vlm.toml clips > first.txt 2> first.err || fail "first run: $(cat first.err)"
# 3 clips x key frames 0, 10, 20: nine new answers.
grep -q '^| 9 | 0 | 9 | 9 | 0 | 0 | 0 | 9000 | 360 |' first.txt || fail "first summary: $(cat first.txt)"
[ "$(report requests)" = 9 ] || fail "server saw $(report requests) requests"
[ "$(report most_in_flight)" = 2 ] || fail "$(report most_in_flight) requests in flight at once, max_in_flight is 2"
grep -q '"violations":\[\]' server.json || fail "schema violations: $(cat server.json)"
# Safe before 1.0 s, unsafe from it, each held for ten frames.
grep -Eq '^5,0.500,[01]?,0,0.800,0$' clips/school_bus_indist_0002/labels.csv || fail "frame 5: $(sed -n 7p clips/school_bus_indist_0002/labels.csv)"
grep -Eq '^10,1.000,[01]?,1,0.900,1$' clips/school_bus_indist_0002/labels.csv || fail "frame 10"
grep -Eq '^29,2.900,[01]?,1,0.900,0$' clips/school_bus_indist_0002/labels.csv || fail "frame 29"
grep -q '"teacher": "vlm"' clips/teacher.json || fail "no teacher.json"
! grep -rq sk-e2e-secret clips first.txt first.err vlm.toml || fail "the API key was written somewhere"

"$lsre" label --config vlm.toml clips > second.txt 2>&1 || fail "second run: $(cat second.txt)"
grep -q '^| 9 | 9 | 0 | 0 |' second.txt || fail "rerun summary: $(cat second.txt)"
[ "$(report requests)" = 9 ] || fail "the rerun sent requests"

# Stop a run half-way and resume it, on fresh clips (no labels, no cache).
rm -rf clips
"$lsre" sim --scenario school_bus --clips 3 --duration 3 --size 16 --out clips > /dev/null
"$lsre" label --config vlm.toml clips > stopped.txt 2>&1 &
label_pid=$!
for _ in $(seq 200); do [ "$(report requests)" -ge 12 ] && break; sleep 0.02; done
kill -INT $label_pid
status=0
wait $label_pid || status=$?
[ $status = 130 ] || fail "a stopped run exits $status, not 130: $(cat stopped.txt)"
grep -q 'the same command resumes' stopped.txt || fail "no resume hint: $(cat stopped.txt)"
sent_before=$(report requests)
"$lsre" label --config vlm.toml clips > resumed.txt 2>&1 || fail "resumed run: $(cat resumed.txt)"
answered=$(sed -n 's/^| 9 | \([0-9]*\) | \([0-9]*\) |.*/\1 \2/p' resumed.txt)
[ -n "$answered" ] || fail "resumed summary: $(cat resumed.txt)"
set -- $answered
[ "$1" -ge 1 ] && [ $(($1 + $2)) = 9 ] || fail "resumed: $1 from the cache and $2 new"
[ $(($(report requests) - sent_before)) = "$2" ] || fail "the resumed run sent other requests than its new answers"
grep -Eq '^10,1.000,[01]?,1,0.900,1$' clips/school_bus_indist_0000/labels.csv || fail "resumed labels"
echo "check-vlm-labelling: ok"
