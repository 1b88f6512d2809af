#!/bin/sh
# A short mutation check, kept as a habit (not part of CI): plants each
# mutation below in a scratch copy of the committed tree, builds the test
# binary meant to catch it, runs that test, and says whether the mutation was
# KILLED (the test failed, as it should) or SURVIVED (a gap in the suite). A
# mutation whose text no longer matches the code says NOT APPLIED: update it.
#
# usage: tests/mutation-check.sh            (from anywhere in the repository)
# Takes a few minutes: one configure and build, then one rebuild per mutation.
set -eu
root=$(git rev-parse --show-toplevel)
scratch=$(mktemp -d "${TMPDIR:-/tmp}/lsre-mutation.XXXXXX")
trap 'git -C "$root" worktree remove --force "$scratch" >/dev/null 2>&1 || rm -rf "$scratch"' EXIT
git -C "$root" worktree add --detach --quiet "$scratch" HEAD
cd "$scratch"
cmake -S . -B build -G Ninja -DLSRE_WITH_TORCH=OFF -DLSRE_WITH_CUDA=OFF > build.log 2>&1
cmake --build build --target models_tests daemon_tests daemon_wiring_tests eval_tests sim_tests >> build.log 2>&1

# file % sed expression % test binary % gtest filter % what the mutation breaks
while IFS='%' read -r file expression binary filter what; do
  cp "$file" "$file.original"
  sed -i "$expression" "$file"
  if cmp -s "$file" "$file.original"; then
    result="NOT APPLIED"
  elif ! cmake --build build --target "$binary" < /dev/null >> build.log 2>&1; then
    result="NOT BUILT"
  elif "build/tests/$binary" --gtest_filter="$filter" < /dev/null > test.log 2>&1; then
    result=SURVIVED
  else
    result=KILLED
  fi
  mv "$file.original" "$file"
  printf '%-11s %-30s %s\n' "$result" "$file" "$what"
done <<'MUTATIONS' | tee results.txt
models/src/monitor.cpp%s/state_hysteresis_.update(report.state_signal)/state_hysteresis_.update(report.value)/%models_tests%Monitor.*%the state reads V_t
models/src/monitor.cpp%s/(2.0F \* metadata.margin)/(2.0F)/%models_tests%Monitor.*%the risk forgets delta
models/src/rollout.cpp%s/+= discount \* margins_\[column\]/+= margins_[column]/%models_tests%Monitor.*:Rollout.*%V_t undiscounted
daemon/src/monitor_tick.cpp%s/    warm_up_left_ = kWarmUpTicks;/    ;/%daemon_wiring_tests%DaemonLockstep.*%no warm-up after a fault
daemon/src/monitor_tick.cpp%s/^    monitor_.reset();$/    ;/%daemon_wiring_tests%DaemonLockstep.*%no model reset after a fault
daemon/src/daemon.cpp%s/  apply("state", metadata.state_band/  if (false) apply("state", metadata.state_band/%daemon_wiring_tests%DaemonLockstep.*%state band overrides ignored
daemon/src/daemon.cpp%s/  apply("warning", metadata.warning_band/  if (false) apply("warning", metadata.warning_band/%daemon_wiring_tests%DaemonLockstep.*%warning band overrides ignored
daemon/src/daemon.cpp%s/any_frame = camera->next(time) || any_frame;/{ if (!camera->next(time)) return false; any_frame = true; }/%daemon_wiring_tests%DaemonLockstep.*%a camera that ends stops the replay
daemon/src/sensor_inputs.cpp%s/if (check.out_of_range != 0)/if (check.out_of_range != 0 \&\& false)/%daemon_wiring_tests%DaemonLockstep.*%out-of-range ego values accepted
daemon/src/sensor_inputs.cpp%s/snapshot.faults |= kFaultCanBusOff;/snapshot.faults |= 0U;/%daemon_tests%MonitorTickInputs.*%CAN bus-off ignored
daemon/src/sensor_inputs.cpp%s/snapshot.faults |= kFaultCanDisconnected;/snapshot.faults |= 0U;/%daemon_tests%MonitorTickInputs.*%a disconnected interface ignored
daemon/src/sensor_inputs.cpp%s/snapshot.faults |= kFaultSensorSnapshot;/;/%daemon_tests%MonitorTickInputs.*%a torn ego read taken as sound
daemon/src/sensor_inputs.cpp%s/if ((camera_faults \& hal::kCameraNoFrame) != 0) faults |= kFaultCameraNoFrame;/;/%daemon_tests%MonitorTickInputs.*%no-frame reason lost
daemon/src/sensor_inputs.cpp%s/(kFaultCameraFront << view)/kFaultCameraFront/%daemon_tests%MonitorTickInputs.*%every camera fault blamed on the front view
tools/eval/src/evaluation_tally.cpp%s/flags.push_back(!(signal\[t\] >= centre) || faults\[t\] != 0);/flags.push_back(!(signal[t] >= centre) || (faults[t] != 0 \&\& false));/%eval_tests%Report.*%unfiltered rows skip FAULT frames
tools/eval/src/evaluation_tally.cpp%s/flags.push_back(hysteresis.update(signal\[t\]) || faults\[t\] != 0);/flags.push_back(hysteresis.update(signal[t]) || (faults[t] != 0 \&\& false));/%eval_tests%Report.*%ablations skip FAULT frames
tools/eval/src/evaluation_tally.cpp%s/for_events ? state_or_warning(clip.shipped) :/for_events ? clip.shipped.flagged :/%eval_tests%Report.*%events without the warning
tools/eval/src/evaluation_tally.cpp%s/if (clip.shipped.faults\[t\] != 0) continue;/;/%eval_tests%Report.*%counterfactuals count FAULT frames
tools/eval/src/evaluation_tally.cpp%s/if (clip.truth\[t\] || clip.truth\[t - 1\] || /if (/%eval_tests%Report.*%the noise of V read on unsafe frames too
tools/eval/src/evaluation_tally.cpp%s/row.agreed += warned == broken/row.agreed += warned != broken/%eval_tests%Report.*%the branch check counts disagreement as agreement
tools/sim/src/plan_branch.cpp%s/^  if (judge(world).unsafe) return true;$/  ;/%sim_tests%PlanBranches.*%a branch not judged at its own frame
tools/eval/src/clip_evaluation.cpp%s/  changed.metadata.horizon = variant.horizon;/  ;/%eval_tests%ClipEvaluator.*%rollout variants keep the model's K
tools/eval/src/clip_evaluation.cpp%s/return limits.school_bus_range;/return 0.5 * limits.school_bus_range;/%eval_tests%ClipEvaluator.*%the heuristic's school-bus range halved
tools/eval/src/clip_evaluation.cpp%s/teacher_flags(meta, result.truth, teacher_.errors)/teacher_flags(meta, result.truth, label::EmulatedTeacherErrors{})/%eval_tests%ClipEvaluator.*%VLM-Only asks the default teacher, not the labeller
tools/eval/src/clip_evaluation.cpp%s/if (teacher_.labelled_the_clips) check_key_frames/if (false) check_key_frames/%eval_tests%ClipEvaluator.*%key-frame labels not checked against the teacher
MUTATIONS
echo "$(grep -c '^KILLED' results.txt) of $(wc -l < results.txt) mutations killed"
