#!/usr/bin/env bash
# Merges the N shard folders OUT/shards/shard-0 .. shard-(N-1) that shards.sbatch wrote into
# OUT/merged: the single run's outputs, to the bit (summary.json's timing fields aside).
# Submit it after the array with --dependency=afterok:<array job id>, as submit.sh does:
# afterok on an array waits for every task, and a failed shard cancels the merge
# (--kill-on-invalid-dep=yes) instead of leaving it pending for ever.
#
# Environment: DROPCAST, DROPCAST_OUT and DROPCAST_SHARDS as for shards.sbatch (the scene
# and the run's flags come from the shards' books).
# Arguments: more flags for `dropcast merge` (--memory-limit-gb).
#SBATCH --job-name=dropcast-merge
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
set -euo pipefail

: "${DROPCAST_OUT:?set DROPCAST_OUT to the output root}"
: "${DROPCAST_SHARDS:?set DROPCAST_SHARDS to the number of shards}"

shards=()
for ((i = 0; i < DROPCAST_SHARDS; i++)); do
    shards+=("$DROPCAST_OUT/shards/shard-$i")
done

export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
# The merge's own time, in its log: summary.json's wall_time_s is the shards' flight
# times added up, not this.
TIMEFORMAT='dropcast merge: %R s wall'
time "${DROPCAST:-dropcast}" merge "${shards[@]}" --out "$DROPCAST_OUT/merged" "$@"
