#!/bin/sh
# lsre eval as a Slurm job array, task i into shard-i; then the merge as a
# job that waits for the whole array:
#   array=$(sbatch --parsable eval.sbatch)
#   sbatch --dependency=afterok:$array eval-merge.sbatch
#SBATCH --job-name=lsre-eval
#SBATCH --array=0-3
#SBATCH --cpus-per-task=2
#SBATCH --mem=2G
set -eu
root=${LSRE_DATA:-/shared/lsre}
index=$((SLURM_ARRAY_TASK_ID - ${SLURM_ARRAY_TASK_MIN:-0}))
exec lsre eval --dataset "$root/paper" --model "${LSRE_MODEL:-$root/models/lsre-v1.safetensors}" --shards 4 \
  --threads 2 --out "$root/eval/shard-$index"
