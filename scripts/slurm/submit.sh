#!/usr/bin/env bash
# Submits a dropcast run as the run's weights (weights.sbatch), N shards that read them (a
# Slurm job array, shards.sbatch) once the weights have succeeded, and their merge
# (merge.sbatch), which starts once every shard has succeeded. Prints the three job ids.
#
#   scripts/slurm/submit.sh SCENE OUT N [RUN FLAGS...]
#   e.g. scripts/slurm/submit.sh scenes/flat-plate-500mm.toml /shared/runs/plate 8 --droplets 10000000
#
# SCENE and OUT must be on a filesystem that every node shares, at the same absolute path:
# each shard records the scene's absolute path, and the merge reads the scene there again.
# RUN FLAGS go to every shard's `dropcast run` (--droplets, --seed, --set KEY=VALUE, ...).
# Environment:
#   DROPCAST                the dropcast binary (default: dropcast on PATH); every node runs
#                           this same file, and shards refuse to merge across versions
#   DROPCAST_CPUS_PER_TASK  CPUs (and so dropcast threads) per shard (default 1)
# sbatch's own variables pass through: SBATCH_PARTITION, SBATCH_ACCOUNT, SBATCH_TIMELIMIT...
# Outputs: OUT/weights (the run's weights), OUT/shards/shard-I (the shards' books),
# OUT/merged (the run's outputs), and the jobs' logs in OUT/logs.
set -euo pipefail

die() {
    echo "submit.sh: $*" >&2
    exit 2
}

(($# >= 3)) || die "usage: submit.sh SCENE OUT N [RUN FLAGS...]"
[[ $3 =~ ^[1-9][0-9]*$ ]] || die "N must be a whole number of shards, 1 or more: $3"
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
# Absolute paths: the jobs may start in another folder, on another node.
scene=$(realpath -e "$1") || die "no scene file $1"
out=$(realpath -m "$2")
shards=$3
shift 3
dropcast=$(command -v "${DROPCAST:-dropcast}") || die "no dropcast binary: set DROPCAST"
dropcast=$(realpath -e "$dropcast")
cpus=${DROPCAST_CPUS_PER_TASK:-1}

mkdir -p "$out/shards" "$out/logs"
export DROPCAST=$dropcast DROPCAST_SCENE=$scene DROPCAST_OUT=$out DROPCAST_SHARDS=$shards
export DROPCAST_WEIGHTS=$out/weights

# --parsable prints "id" or "id;cluster".
weights=$(sbatch --parsable --export=ALL --cpus-per-task="$cpus" \
    --output="$out/logs/weights.out" "$here/weights.sbatch" "$@")
weights=${weights%%;*}
array=$(sbatch --parsable --export=ALL --array="0-$((shards - 1))" \
    --dependency="afterok:$weights" --kill-on-invalid-dep=yes \
    --cpus-per-task="$cpus" --output="$out/logs/shard-%a.out" \
    "$here/shards.sbatch" "$@")
array=${array%%;*}
# afterok on an array job waits for all its tasks; a failed one cancels the merge rather
# than leaving it pending with DependencyNeverSatisfied.
merge=$(sbatch --parsable --export=ALL --dependency="afterok:$array" \
    --kill-on-invalid-dep=yes --output="$out/logs/merge.out" \
    "$here/merge.sbatch")
merge=${merge%%;*}

echo "weights: job $weights ($cpus CPU), in $out/weights"
echo "shards: job $array (array 0-$((shards - 1)), $cpus CPU each, after the weights), books in $out/shards"
echo "merge:  job $merge (after every shard succeeds), outputs in $out/merged"
