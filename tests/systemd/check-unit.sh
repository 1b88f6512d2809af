#!/usr/bin/env bash
# Checks systemd/lsred.service the way systemd reads it:
#   - `systemd-analyze verify` on a copy whose ExecStart points at the lsred
#     just built (verify wants the binary to exist; the rest is unchanged);
#   - `systemd-analyze security --offline=true`: fails above an exposure of 3.0.
# Usage: check-unit.sh UNIT LSRED
set -euo pipefail
unit=$1
lsred=$2
limit=3.0

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
sed "s|/usr/sbin/lsred|$lsred|" "$unit" >"$work/lsred.service"

echo "== systemd-analyze verify"
if ! output=$(systemd-analyze verify "$work/lsred.service" 2>&1); then
  echo "$output"
  echo "FAIL: systemd-analyze verify"
  exit 1
fi
if [[ -n "$output" ]]; then
  echo "$output"
  echo "FAIL: systemd-analyze verify printed warnings"
  exit 1
fi
echo "ok"

echo "== systemd-analyze security --offline=true"
report=$(systemd-analyze security --offline=true "$unit" 2>&1 || true)
exposure=$(sed -n 's/.*Overall exposure level for lsred.service: \([0-9.]*\).*/\1/p' <<<"$report")
if [[ -z "$exposure" ]]; then
  echo "$report" | tail -20
  echo "FAIL: no exposure level in the report"
  exit 1
fi
echo "exposure $exposure (limit $limit)"
awk -v exposure="$exposure" -v limit="$limit" 'BEGIN { exit !(exposure <= limit) }' || {
  echo "$report" | grep -E '^✗' | head -30
  echo "FAIL: exposure $exposure is above $limit"
  exit 1
}
