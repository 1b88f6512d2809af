#!/bin/sh
# Runs a command and passes only when it exits with the expected status AND
# its output (stdout and stderr together) matches an extended regular
# expression. ctest's PASS_REGULAR_EXPRESSION alone ignores the exit status,
# so a command that printed the right line and then failed would pass.
#
# usage: expect_output.sh EXIT_STATUS REGEX COMMAND [ARGUMENT...]
set -u
if [ $# -lt 3 ]; then
  echo "usage: $0 EXIT_STATUS REGEX COMMAND [ARGUMENT...]" >&2
  exit 64
fi
expected=$1
pattern=$2
shift 2
output=$("$@" 2>&1)
status=$?
printf '%s\n' "$output"
if [ "$status" -ne "$expected" ]; then
  echo "expect_output: exited $status, expected $expected" >&2
  exit 1
fi
if ! printf '%s\n' "$output" | tr '\n' ' ' | grep -Eq -- "$pattern"; then
  echo "expect_output: no match for: $pattern" >&2
  exit 1
fi
