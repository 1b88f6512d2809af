#!/bin/sh
# A subscriber typed by the ROS 2 interface package alone receives lsred's
# samples with lsred's values: every risk report it gets in a lockstep replay
# equals, field for field, the line lsred's --output wrote for that tick; the
# health it gets in a real-time run names lsred's model and engine.
# Usage: check-subscriber.sh SUBSCRIBER LSRE LSRED CONFIG_DIR WORK_DIR DDS_DOMAIN
set -eu
subscriber=$1 lsre=$2 lsred=$3 config_dir=$4 work=$5 domain=$6
rm -rf "$work" && mkdir -p "$work" && cd "$work"
fail() { echo "check-subscriber: $*" >&2; exit 1; }
dds_config="file://$config_dir/cyclonedds.xml"

"$lsre" sim --scenario school_bus --seed 4 --out clips > /dev/null
clip=clips/school_bus_indist_0000
sed -e "s#\"\.\./models/#\"$config_dir/../models/#" -e "s#dbc = \"ego.dbc\"#dbc = \"$config_dir/ego.dbc\"#" \
    -e "s#cyclonedds_config = \"cyclonedds.xml\"#cyclonedds_config = \"$config_dir/cyclonedds.xml\"\ndomain = $domain#" \
    -e "s#^enabled = true#enabled = false#" "$config_dir/demo.toml" > lsred.toml

# Lockstep: every tick's report, published and written to lsred.csv.
"$subscriber" "$domain" "$dds_config" received.csv health.txt 2> subscriber.err & subscriber_pid=$!
sleep 1  # the reader is up before the first report
"$lsred" --config lsred.toml --replay "$clip" --lockstep --output lsred.csv 2> lsred.err || fail "lsred: $(cat lsred.err)"
wait $subscriber_pid || fail "no report received: $(cat subscriber.err)"
received=$(($(wc -l < received.csv) - 1))
[ "$received" -ge 20 ] || fail "only $received reports received"
# Every received line is lsred's own line for its tick.
missing=$(grep -v -x -F -f lsred.csv received.csv || true)
[ -z "$missing" ] || fail "received reports that lsred did not write: $missing"
echo "check-subscriber: $received of $(($(wc -l < lsred.csv) - 1)) reports received, each equal to lsred's"

# Real time, for the health topic (once a second).
"$subscriber" "$domain" "$dds_config" realtime.csv health.txt 2> subscriber.err & subscriber_pid=$!
sleep 1
status=0
timeout --signal=INT 3 "$lsred" --config lsred.toml --replay "$clip" 2> lsred-realtime.err || status=$?
[ $status -eq 0 ] || [ $status -eq 124 ] || fail "lsred exited $status: $(cat lsred-realtime.err)"
wait $subscriber_pid || fail "no report received in real time: $(cat subscriber.err)"
[ -f health.txt ] || fail "no health sample received"
model=$(sed -n 's/.*lsred: model \([^ ]*\) sha256:\([0-9a-f]*\),.*/\1 sha256:\2/p' lsred-realtime.err)
grep -q "^model_id $model" health.txt || fail "health names another model than lsred's '$model': $(cat health.txt)"
grep -q "^engine cpu$" health.txt || fail "health's engine is not cpu: $(cat health.txt)"
grep -q "^ticks [1-9]" health.txt || fail "health counts no tick: $(cat health.txt)"
echo "check-subscriber: health received: $(tr '\n' ' ' < health.txt)"
