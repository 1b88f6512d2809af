#!/bin/sh
# lsre label as a Slurm job array: task i labels the clips of shard i/8 of a
# dataset on the shared file system. With a VLM (LSRE_VLM_CONFIG) the tasks
# share the answer cache in the dataset folder: a rerun task asks again only
# what was not answered. Task 0 writes teacher.json.
#SBATCH --job-name=lsre-label
#SBATCH --array=0-7
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
set -eu
dataset=${LSRE_DATASET:-/shared/lsre/drives}
if [ -n "${LSRE_VLM_CONFIG:-}" ]; then
  exec lsre label --dataset "$dataset" --config "$LSRE_VLM_CONFIG" --shards 8
fi
exec lsre label --dataset "$dataset" --shards 8
