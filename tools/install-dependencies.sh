#!/usr/bin/env bash
# Installs every Debian 12 package that lsre needs to build, test and run
# (docs/architecture.md section 3). Idempotent: when everything is present it changes
# nothing and sends no request to the archive. Runs as root or through sudo.
set -euo pipefail

packages=(
  # toolchain and build
  build-essential cmake ninja-build pkg-config git
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev libboost-dev
  # the local HTTP server the VLM client is tested against
  libcpp-httplib-dev
  # libraries of the product
  libeigen3-dev libopencv-dev
  cyclonedds-dev cyclonedds-tools
  libsystemd-dev libtomlplusplus-dev libcli11-dev nlohmann-json3-dev
  libcurl4-openssl-dev libssl-dev
  # SocketCAN user-space tools (candump logs, cansend) for tests, and what
  # the SocketCAN VM test boots with (tests/hal/vm/)
  can-utils qemu-system-x86 busybox-static xz-utils
  # systemd-analyze, for the lsred.service checks
  systemd
  # GStreamer elements (videotestsrc, appsink) for the live-camera tests
  gstreamer1.0-plugins-base
  # training: libtorch, and an optimised BLAS so that its matrix products do
  # not fall back to the reference BLAS (about 30 times slower)
  libtorch-dev libopenblas0-pthread
  # lsre eval's plots (tools/eval/plot_risk.py)
  python3 python3-matplotlib
  # the ROS 2 interface package's check (rosidl translate and its parser;
  # translate reads package.xml with catkin_pkg and writes with empy, which
  # rosidl-tools does not pull in)
  rosidl-tools python3-rosidl python3-catkin-pkg python3-empy
  # the Debian package's check (cpack -G DEB, then lintian)
  lintian dpkg-dev
  # the fuzz harnesses (tests/fuzz/): clang with libFuzzer and the sanitizers
  clang-14 libclang-rt-14-dev
)

missing=()
for package in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$package" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$package")
done

# Debian's stock kernel for the SocketCAN VM test, unpacked (not installed).
can_vm_dir=${LSRE_CAN_VM_DIR:-/var/cache/lsre/can-vm}
kernel_ready() { [[ -f "$can_vm_dir/current" && -f "$can_vm_dir/$(cat "$can_vm_dir/current")/ready" ]]; }

if [[ ${#missing[@]} -eq 0 ]] && kernel_ready; then
  echo "install-dependencies: all ${#packages[@]} packages present, VM kernel in $can_vm_dir"
  exit 0
fi

if [[ $(id -u) -eq 0 ]]; then
  as_root=()
elif command -v sudo >/dev/null 2>&1; then
  as_root=(sudo)
else
  echo "install-dependencies: missing packages (${missing[*]}) or VM kernel, and neither root nor sudo" >&2
  exit 1
fi

# The SocketCAN VM test needs it; CI must run that test, so a failure here is
# an error, with what failed, not a test that silently skips.
prepare_kernel() {
  if ! "${as_root[@]}" "$(dirname "$0")/../tests/hal/vm/prepare-kernel.sh" "$can_vm_dir"; then
    echo "install-dependencies: could not prepare the VM kernel for the SocketCAN test in $can_vm_dir" >&2
    exit 1
  fi
}

if [[ ${#missing[@]} -eq 0 ]]; then
  prepare_kernel
  exit 0
fi

echo "install-dependencies: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
log=$(mktemp -t lsre-apt.XXXXXX.log)
# apt's per-package chatter goes to a log; it is shown only when a step fails.
if ! { "${as_root[@]}" apt-get update -qq &&
       "${as_root[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"; } >"$log" 2>&1; then
  tail -n 40 "$log" >&2
  echo "install-dependencies: apt-get failed; full log in $log" >&2
  exit 1
fi
rm -f "$log"
prepare_kernel
echo "install-dependencies: done"
