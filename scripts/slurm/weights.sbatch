#!/usr/bin/env bash
# The weights of a dropcast run, once for all its shards: `dropcast weights SCENE` into
# OUT/weights, which every task of shards.sbatch then reads (`run --shard I/N --weights`)
# instead of drawing every droplet of the run itself. submit.sh submits it before the
# shards; see docs/src/clusters.md.
#
# Environment: DROPCAST, DROPCAST_SCENE and DROPCAST_OUT as for shards.sbatch.
# Arguments: the shards' flags, the same (--droplets, --seed, --set KEY=VALUE,
# --memory-limit-gb): weights of other flags are refused by the shards.
#SBATCH --job-name=dropcast-weights
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
set -euo pipefail

: "${DROPCAST_SCENE:?set DROPCAST_SCENE to the scene file}"
: "${DROPCAST_OUT:?set DROPCAST_OUT to the output root}"

# Drawing the droplets runs on every CPU Slurm allotted.
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}

exec "${DROPCAST:-dropcast}" weights "$DROPCAST_SCENE" --out "$DROPCAST_OUT/weights" "$@"
