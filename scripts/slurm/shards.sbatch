#!/usr/bin/env bash
# One shard of a dropcast run per array task: task I of an array of N flies
# `dropcast run SCENE --shard I/N` into OUT/shards/shard-I, for merge.sbatch to combine.
# scripts/slurm/submit.sh submits both; see docs/src/clusters.md.
#
# Environment (submit.sh sets it; sbatch passes it on with --export=ALL):
#   DROPCAST        the dropcast binary (default: dropcast on PATH)
#   DROPCAST_SCENE  the scene file, at an absolute path that every node sees
#   DROPCAST_OUT    the output root, on a filesystem that every node and the merge share
#   DROPCAST_SHARDS N (default: the array's task count)
#   DROPCAST_WEIGHTS the run's weights from weights.sbatch (OUT/weights); unset, each shard
#                   draws every droplet of the run first, to weigh them
# Arguments: more flags for `dropcast run`, the same for every shard (--droplets, --seed,
# --set KEY=VALUE, --memory-limit-gb).
#
# Submit by hand: DROPCAST_SCENE=... DROPCAST_OUT=... DROPCAST_SHARDS=8 \
#   sbatch --array=0-7 --cpus-per-task=4 shards.sbatch --droplets 10000000
#SBATCH --job-name=dropcast-shard
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
set -euo pipefail

: "${DROPCAST_SCENE:?set DROPCAST_SCENE to the scene file}"
: "${DROPCAST_OUT:?set DROPCAST_OUT to the output root}"
: "${SLURM_ARRAY_TASK_ID:?submit as an array job: sbatch --array=0-<N-1>}"
# N from the environment first: a failed task resubmitted alone (--array=5) is an array of
# one, and its SLURM_ARRAY_TASK_COUNT would say 1.
shards=${DROPCAST_SHARDS:-${SLURM_ARRAY_TASK_COUNT:?set DROPCAST_SHARDS}}

# dropcast flies on rayon's threads, one per CPU of the machine unless told: give it the
# CPUs Slurm allotted, not the whole node's.
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}

weights=()
if [[ -n ${DROPCAST_WEIGHTS:-} ]]; then
    weights=(--weights "$DROPCAST_WEIGHTS")
fi
exec "${DROPCAST:-dropcast}" run "$DROPCAST_SCENE" \
    --out "$DROPCAST_OUT/shards/shard-$SLURM_ARRAY_TASK_ID" \
    --shard "$SLURM_ARRAY_TASK_ID/$shards" "${weights[@]}" "$@"
