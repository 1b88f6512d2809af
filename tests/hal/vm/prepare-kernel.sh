#!/usr/bin/env bash
# Puts Debian's stock kernel and its four CAN modules into a folder, for the
# SocketCAN VM test (run-in-can-vm.sh). The kernel package is downloaded with
# `apt-get download` and unpacked there, never installed: this machine keeps
# its own kernel. Debian's cloud kernel has no CAN, so it is linux-image-amd64's.
# The uncompressed vmlinux is extracted too: qemu boots it directly (PVH
# entry), which saves the seconds the XZ decompressor takes under emulation.
# Usage: prepare-kernel.sh DIR   (idempotent: does nothing when DIR is ready)
set -euo pipefail
dir=${1:?usage: prepare-kernel.sh DIR}

kernel_package() {
  { apt-cache depends linux-image-amd64 2>/dev/null || true; } | awk '/Depends: linux-image-[0-9]/ {print $2; exit}'
}
package=$(kernel_package)
if [[ -z "$package" ]]; then  # a machine whose package lists were never fetched
  apt-get update -qq >/dev/null 2>&1 || true
  package=$(kernel_package)
fi
if [[ -z "$package" ]]; then
  echo "prepare-kernel: apt-cache knows no linux-image-amd64 (run apt-get update?)" >&2
  exit 1
fi
version=${package#linux-image-}
if [[ -f "$dir/$version/ready" ]]; then
  echo "prepare-kernel: $dir/$version is ready"
  exit 0
fi

modules=(drivers/net/can/dev/can-dev.ko net/can/can.ko net/can/can-raw.ko drivers/net/can/vcan.ko)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "prepare-kernel: downloading $package (not installing it)"
# As root, apt warns that its _apt sandbox user cannot write here; harmless.
if ! (cd "$work" && apt-get download -qq "$package" >"$work/download.log" 2>&1); then
  grep -v '_apt' "$work/download.log" >&2 || true
  echo "prepare-kernel: apt-get download $package failed" >&2
  exit 1
fi
members=("./boot/vmlinuz-$version")
for module in "${modules[@]}"; do members+=("./lib/modules/$version/kernel/$module"); done
dpkg-deb --fsys-tarfile "$work"/"$package"_*.deb | tar -x -C "$work" "${members[@]}"

mkdir -p "$dir/$version/modules"
for module in "${modules[@]}"; do cp "$work/lib/modules/$version/kernel/$module" "$dir/$version/modules/"; done
cp "$work/boot/vmlinuz-$version" "$dir/$version/vmlinuz"
offset=$(LC_ALL=C grep -aboP '\xfd7zXZ\x00' "$dir/$version/vmlinuz" | head -1 | cut -d: -f1 || true)
if [[ -n "$offset" ]]; then
  { tail -c +$((offset + 1)) "$dir/$version/vmlinuz" || true; } | xz -dc --single-stream >"$dir/$version/vmlinux" 2>/dev/null || true
  # Only a vmlinux with a PVH note (type 0x12) can be booted without its bzImage wrapper.
  notes=$(readelf -n "$dir/$version/vmlinux" 2>/dev/null || true)
  [[ "$notes" == *'note type: (0x00000012)'* ]] || rm -f "$dir/$version/vmlinux"
fi
echo "$version" >"$dir/current"
touch "$dir/$version/ready"
echo "prepare-kernel: $dir/$version ready ($(du -sh "$dir/$version" | cut -f1))"
