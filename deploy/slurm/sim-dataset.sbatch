#!/bin/sh
# lsre sim dataset as a Slurm job array: task i of 0-3 renders the clips of
# shard i/4 (SLURM_ARRAY_TASK_ID minus SLURM_ARRAY_TASK_MIN gives i, so an
# array 1-4 works too); task 0 also writes splits.json. Rerun a failed task
# alone with sbatch --array=<its id> sim-dataset.sbatch.
#SBATCH --job-name=lsre-sim-dataset
#SBATCH --array=0-3
#SBATCH --cpus-per-task=2
#SBATCH --mem=2G
set -eu
exec lsre sim dataset --preset paper --out "${LSRE_DATA:-/shared/lsre}/paper" --shards 4 --threads 2
