#!/bin/sh
# The Debian package as a vehicle image gets it: cpack -G DEB in the build
# folder, lintian (no error, no warning), the contents, conffiles and unit
# checked, then the package unpacked into a scratch root, where its own lsre
# simulates a clip (with its own default DBC) and its own lsred checks the
# installed configuration, model and DBC against that clip.
# Usage: check-package.sh BUILD_DIR WORK_DIR
set -eu
build=$1 work=$2
rm -rf "$work" && mkdir -p "$work" && cd "$work" && work=$(pwd)
fail() { echo "check-package: $*" >&2; exit 1; }

cpack -G DEB -B "$work/out" --config "$build/CPackConfig.cmake" > cpack.log 2>&1 || fail "cpack: $(cat cpack.log)"
deb=$(ls out/lsre_*.deb)
echo "check-package: $deb, $(stat -c %s "$deb") bytes"

# lintian: any error or warning fails (info and pedantic tags are printed only).
# (lintian exits non-zero on an error tag and when it cannot run at all.)
status=0
lintian --tag-display-limit 0 "$deb" > lintian.txt 2> lintian.err || status=$?
cat lintian.txt
! grep -q '^[EW]: ' lintian.txt || fail "lintian: $(grep '^[EW]: ' lintian.txt)"
[ $status -eq 0 ] || fail "lintian exited $status: $(cat lintian.err)"

dpkg-deb -x "$deb" root && dpkg-deb -e "$deb" control
for path in usr/bin/lsre usr/sbin/lsred etc/lsre/lsred.toml etc/lsre/ego.dbc etc/lsre/lsre_output.dbc \
            etc/lsre/cyclonedds.xml usr/lib/systemd/system/lsred.service usr/lib/sysusers.d/lsre.conf \
            usr/share/lsre/models/lsre-v1.safetensors usr/share/lsre/idl/SemanticRisk.idl \
            usr/share/lsre/ros2/lsre/package.xml usr/share/lsre/ros2/lsre/msg/SemanticRisk.msg \
            usr/share/man/man8/lsred.8.gz usr/share/man/man1/lsre.1.gz usr/share/doc/lsre/copyright; do
  [ -f "root/$path" ] || fail "the package lacks /$path"
done
for conffile in lsred.toml ego.dbc lsre_output.dbc cyclonedds.xml; do
  grep -q -x "/etc/lsre/$conffile" control/conffiles || fail "/etc/lsre/$conffile is not a conffile"
done
grep -q -x 'ExecStart=/usr/sbin/lsred --config /etc/lsre/lsred.toml' root/usr/lib/systemd/system/lsred.service ||
  fail "the unit does not start the installed lsred with the installed config"
grep -q '^path = "/usr/share/lsre/models/lsre-v1.safetensors"$' root/etc/lsre/lsred.toml ||
  fail "the installed lsred.toml does not name the installed model"
gzip -t root/usr/share/man/man8/lsred.8.gz root/usr/share/man/man1/lsre.1.gz

# From the scratch root: its lsre finds its own DBC; its lsred checks the
# installed files, their absolute paths moved under the root.
root/usr/bin/lsre sim --scenario school_bus --seed 4 --out clips > /dev/null
root/usr/bin/lsre sim --help | grep -q -- "--dbc TEXT=$work/root/usr/share/lsre/dbc/ego.dbc" ||
  fail "the unpacked lsre does not default to its own DBC: $(root/usr/bin/lsre sim --help | grep -- --dbc)"
sed -e "s#\"/usr/#\"$work/root/usr/#" -e "s#\"/etc/#\"$work/root/etc/#" root/etc/lsre/lsred.toml > rooted.toml
root/usr/sbin/lsred --check-config --config rooted.toml --replay clips/school_bus_indist_0000 \
  --recordings "$work/recordings" || fail "lsred --check-config from the unpacked package failed"
echo "check-package: contents"
dpkg-deb -c "$deb" | awk '{print $3, $6}'
