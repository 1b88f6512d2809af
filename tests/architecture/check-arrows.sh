#!/bin/sh
# The arrows of docs/architecture.md section 2, checked in the code: every
# `#include "lsre/<part>/..."` of a folder names a part that folder may use,
# and tools/ reaches into daemon/ only through daemon/interface/ (the config
# file lsred reads, its CAN frame, its DDS topics). Prints each include that
# breaks an arrow as file:line and exits 1; exits 0 when none does.
# Usage: check-arrows.sh SOURCE_DIR
set -eu
root=${1:?usage: check-arrows.sh SOURCE_DIR}
cd "$root"
broken=0

# folder, then the include parts it may use (its own included)
allowed() {
  case $1 in
    rt) echo "rt" ;;
    config) echo "config" ;;
    hal) echo "hal rt" ;;
    models) echo "models rt" ;;
    daemon/interface) echo "daemon config hal models rt" ;;
    daemon) echo "daemon config hal models rt" ;;
    tools/sim) echo "sim hal rt" ;;
    tools/dataset) echo "dataset hal rt" ;;
    tools/label) echo "label dataset sim config models hal rt" ;;
    tools/eval) echo "eval dataset label sim models hal rt" ;;
    tools/train) echo "train dataset eval label sim models hal rt" ;;
    tools/lsre) echo "sim dataset label eval train daemon config models hal rt" ;;
  esac
}

check_folder() {
  folder=$1
  parts=$(allowed "$folder")
  # daemon/interface is checked on its own; tools/lsre's own folder is tools/lsre.
  exclude=""
  [ "$folder" = daemon ] && exclude="daemon/interface"
  grep -rnE '^#include "lsre/[a-z_]+/' "$folder" --include='*.hpp' --include='*.cpp' --include='*.cu' --include='*.cuh' |
    while IFS= read -r hit; do
      file=${hit%%:*}
      case $file in "$exclude"/*) [ -n "$exclude" ] && continue ;; esac
      part=$(echo "$hit" | sed -E 's/.*#include "lsre\/([a-z_]+)\/.*/\1/')
      ok=0
      for allowed_part in $parts; do [ "$part" = "$allowed_part" ] && ok=1; done
      if [ "$ok" = 0 ]; then
        echo "$hit: $folder may not use lsre/$part"
        echo broken >> "$marks"
      fi
    done
}

marks=$(mktemp)
trap 'rm -f "$marks"' EXIT
for folder in rt config hal models daemon/interface daemon tools/sim tools/dataset tools/label tools/eval tools/train tools/lsre; do
  check_folder "$folder"
done

# tools/ reaches daemon/ code through the interface only.
grep -rnE '^#include "lsre/daemon/[a-z_]+\.hpp"' tools --include='*.hpp' --include='*.cpp' |
  while IFS= read -r hit; do
    header=$(echo "$hit" | sed -E 's/.*#include "(lsre\/daemon\/[a-z_]+\.hpp)".*/\1/')
    if [ ! -f "daemon/interface/include/$header" ]; then
      echo "$hit: $header is lsred's own, not daemon/interface/"
      echo broken >> "$marks"
    fi
  done
grep -rnoE 'lsre::daemon[a-z_]*' tools --include=CMakeLists.txt | grep -vE ':lsre::daemon_(config|dds)$' |
  while IFS= read -r hit; do
    echo "$hit: tools/ links lsred's own library; link lsre::daemon_config, lsre::daemon_dds or lsre::risk_frame"
    echo broken >> "$marks"
  done

if [ -s "$marks" ]; then
  exit 1
fi
echo "every include and link follows the arrows of docs/architecture.md"
