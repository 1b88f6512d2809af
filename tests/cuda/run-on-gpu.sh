#!/bin/sh
# The GPU checks of the CUDA engine, in one run on a machine with a GPU and
# the CUDA 13 toolkit: configure and build with LSRE_WITH_CUDA, run the parity
# tests (which SKIP without a GPU: here they must not), then time both engines
# with `lsre bench model --engine both`, and print a short table last.
# Usage: tests/cuda/run-on-gpu.sh [BUILD_DIR]
set -eu
build=${1:-build-cuda}
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DLSRE_WITH_CUDA=ON -DLSRE_WITH_TORCH=OFF > "$build.configure.log"
cmake --build "$build" --target cuda_tests lsre > "$build.build.log"
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader
status=0
# Every test but the one for machines without a GPU; none may skip here.
"$build"/tests/cuda_tests --gtest_filter=-CudaEngine.AMissingGpuIsNamedNotReplaced > "$build.parity.txt" 2>&1 ||
  status=$?
cat "$build.parity.txt"
[ $status = 0 ] || { echo "run-on-gpu: the parity tests failed (exit $status)" >&2; exit 1; }
if grep -q "SKIPPED \]" "$build.parity.txt"; then echo "run-on-gpu: GPU tests were skipped" >&2; exit 1; fi
"$build"/tools/lsre bench model --engine both --no-torch --ticks 2000 | tee "$build.bench.txt"
echo "--- summary"
grep -E '^\| (lsre cpu|cuda) +\| (whole step|device)' "$build.bench.txt"
grep -E 'cuda engine:' "$build.bench.txt"
