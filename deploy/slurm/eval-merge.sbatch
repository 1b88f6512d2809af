#!/bin/sh
# The report of the four eval shards (see eval.sbatch): the same report.md,
# report.json and plots as one run over every test clip.
#SBATCH --job-name=lsre-eval-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
set -eu
root=${LSRE_DATA:-/shared/lsre}
exec lsre eval merge "$root"/eval/shard-0 "$root"/eval/shard-1 "$root"/eval/shard-2 "$root"/eval/shard-3 \
  --out "$root/eval/report"
