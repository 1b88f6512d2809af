#!/usr/bin/env bash
# Runs a test program inside a small qemu VM whose kernel has SocketCAN, with
# a vcan0 interface up: this machine's kernel has no CAN. The VM boots
# Debian's stock kernel (from prepare-kernel.sh) under software emulation with
# an initramfs of static busybox, the CAN modules, the program, the tools
# named with --tool, and every shared library they need; it prints what the
# program prints on its serial console and exits with the program's status.
#
# Usage: run-in-can-vm.sh --kernel-dir DIR [--tool NAME]... [--copy SRC:DEST]... -- PROGRAM [ARGS...]
# Exit: the program's status; 77 (ctest's SKIPPED) when qemu, busybox-static
# or the prepared kernel is missing, with the reason on stdout.
set -euo pipefail

kernel_dir=
tools=()
copies=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --kernel-dir) kernel_dir=$2; shift 2 ;;
    --tool) tools+=("$2"); shift 2 ;;
    --copy) copies+=("$2"); shift 2 ;;
    --) shift; break ;;
    *) echo "run-in-can-vm: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[[ $# -ge 1 ]] || { echo "run-in-can-vm: no program given" >&2; exit 2; }
program=$(readlink -e "$1") || { echo "run-in-can-vm: no program '$1'" >&2; exit 2; }
shift

skip() { echo "SKIPPED: $*"; exit 77; }
command -v qemu-system-x86_64 >/dev/null || skip "qemu-system-x86_64 is not installed (tools/install-dependencies.sh installs it)"
busybox=$(command -v busybox || true)
[[ -n "$busybox" ]] && ! ldd "$busybox" >/dev/null 2>&1 || skip "no static busybox (package busybox-static)"
version=$(cat "$kernel_dir/current" 2>/dev/null || true)
[[ -n "$version" && -f "$kernel_dir/$version/ready" ]] ||
  skip "no prepared kernel in '$kernel_dir' (tools/install-dependencies.sh prepares it with tests/hal/vm/prepare-kernel.sh)"
kernel=$kernel_dir/$version/vmlinux
[[ -f "$kernel" ]] || kernel=$kernel_dir/$version/vmlinuz

root=$(mktemp -d)
trap 'rm -rf "$root"' EXIT
mkdir -p "$root"/{bin,dev,proc,sys,tmp,modules}
cp "$busybox" "$root/bin/busybox"
cp "$kernel_dir/$version"/modules/*.ko "$root/modules/"

# A binary and every library the dynamic loader would map for it, at the same paths.
add_binary() {
  local source=$1 destination=$2
  mkdir -p "$root/$(dirname "$destination")"
  cp "$source" "$root/$destination"
  local library
  # A static binary or a script has no libraries: ldd fails, nothing to copy.
  for library in $(ldd "$source" 2>/dev/null | grep -oE '/[^ ]+' || true); do
    mkdir -p "$root/$(dirname "$library")"
    cp -L "$library" "$root/$library"
  done
}
add_binary "$program" /test/program
for tool in "${tools[@]}"; do
  path=$(command -v "$tool") || skip "'$tool' is not installed"
  add_binary "$path" "/usr/bin/$tool"
done
for copy in "${copies[@]}"; do
  mkdir -p "$root/$(dirname "${copy#*:}")"
  cp "${copy%%:*}" "$root/${copy#*:}"
done

quoted_arguments=
[[ $# -eq 0 ]] || quoted_arguments=$(printf ' %q' "$@")
cat >"$root/init" <<INIT
#!/bin/busybox sh
/bin/busybox --install -s /bin
export PATH=/bin:/usr/bin
mount -t proc proc /proc; mount -t sysfs sys /sys; mount -t devtmpfs dev /dev
# can-dev before can, can before can-raw: the order the modules depend on each other.
for module in can-dev can can-raw vcan; do insmod /modules/\$module.ko || echo "insmod \$module failed"; done
ip link add dev vcan0 type vcan && ip link set vcan0 up || echo "vcan0 could not be created"
cd /tmp
/test/program$quoted_arguments
echo "PROGRAM_EXIT=\$?"
reboot -f
INIT
chmod +x "$root/init"
(cd "$root" && find . | "$busybox" cpio -o -H newc 2>/dev/null) >"$root.cpio"
trap 'rm -rf "$root" "$root.cpio"' EXIT

log=$(mktemp)
trap 'rm -rf "$root" "$root.cpio" "$log"' EXIT
started=$(date +%s%N)
# -accel tcg: no KVM here. ACPI stays on: under emulation the kernel needs its
# timers to calibrate the TSC. The guest's reboot -f ends qemu (-no-reboot).
timeout "${LSRE_VM_TIMEOUT:-300}" qemu-system-x86_64 -accel tcg -M pc -cpu max -m 512 -smp 1 \
  -nodefaults -display none -serial stdio -no-reboot \
  -kernel "$kernel" -initrd "$root.cpio" \
  -append "console=ttyS0 panic=-1 quiet cryptomgr.notests rodata=off mitigations=off" \
  </dev/null | tr -d '\r' | tee "$log" || true
echo "run-in-can-vm: kernel $version, VM ran $(( ($(date +%s%N) - started) / 1000000 )) ms"
status=$(sed -n 's/^PROGRAM_EXIT=\([0-9]*\)$/\1/p' "$log" | tail -1)
[[ -n "$status" ]] || { echo "run-in-can-vm: the program did not finish (crash or timeout)"; exit 1; }
exit "$status"
