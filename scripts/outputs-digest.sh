#!/usr/bin/env bash
# Digests of every output of every shipped scene, and of trace, plant, a run in shards and
# a nozzle calibration, to compare two builds byte for byte (a refactoring must leave them
# unchanged). Timing fields are left out of summary.json, temporary paths out of what the
# commands print, and of provenance.json only the inputs' hashes are kept (its call and the
# build's commit name the build and its folders).
#
#   scripts/outputs-digest.sh target/release/dropcast DROPLETS > before.txt
#   ... change, rebuild ...
#   scripts/outputs-digest.sh target/release/dropcast DROPLETS > after.txt
#   diff before.txt after.txt
set -euo pipefail
dropcast=${1:?usage: outputs-digest.sh DROPCAST [DROPLETS]}
droplets=${2:-20000}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$(dirname "$0")/.."
digest_folder() {
    (cd "$1" && find . -type f | LC_ALL=C sort | while read -r f; do
        case "$f" in
            *summary.json) sed -E '/"(wall_time_s|droplets_per_s)"/d' "$f" |
                sha256sum | sed "s|-|$f|" ;;
            *provenance.json) grep '"xxh3_64"' "$f" | sha256sum | sed "s|-|$f|" ;;
            *resolved_scene.toml) grep -v '^#' "$f" | sha256sum | sed "s|-|$f|" ;;
            *) sha256sum "$f" ;;
        esac
    done)
}
for scene in scenes/*.toml; do
    name=$(basename "$scene" .toml)
    echo "== $name check"
    # Less what the machine has free, which changes from one moment to the next.
    "$dropcast" check "$scene" 2>&1 | sed -E 's/, of [0-9.]+ GB it may use//' | sha256sum
    echo "== $name run"
    "$dropcast" run "$scene" --droplets "$droplets" --out "$work/$name" >/dev/null 2>&1 ||
        echo "exit $?"
    [ -d "$work/$name" ] && digest_folder "$work/$name"
done
# The commands beyond run: a traced droplet (and a refused one), a plant, a run in shards
# merged, a nozzle calibrated.
echo "== trace"
"$dropcast" trace --diameter-um 100 --height-m 0.5 | sha256sum
"$dropcast" trace --diameter-um 30 --height-m 2 --wind-m-s 3 --velocity-m-s 0,0,-10 | sha256sum
"$dropcast" trace --diameter-um 100 --height-m 0.5 --max-steps 3 2>&1 | sha256sum || true
"$dropcast" trace --diameter-um 0.5 --height-m 30 --max-step-s 1e-4 2>&1 | sha256sum || true
echo "== plant"
"$dropcast" plant --crop wheat --bbch 39 --out "$work/plant.obj" --side-view "$work/side.svg" |
    sed "s|$work|WORK|g" | sha256sum
sha256sum < "$work/plant.obj"
sha256sum < "$work/side.svg"
echo "== shards"
plate=scenes/flat-plate-500mm.toml
"$dropcast" weights "$plate" --droplets "$droplets" --out "$work/weights" >/dev/null
for i in 0 1; do
    "$dropcast" run "$plate" --droplets "$droplets" --shard "$i/2" --weights "$work/weights" \
        --out "$work/shard-$i" >/dev/null
done
"$dropcast" merge "$work/shard-0" "$work/shard-1" --out "$work/merged" >/dev/null
digest_folder "$work/merged"
echo "== nozzle calibrate"
"$dropcast" nozzle calibrate assets/nozzles/11003-3bar-fitted.toml --fan-angle-deg 110 \
    --co-flow-m-s 0.9 --check-droplets 20000 --out "$work/calibrated.toml" \
    --report "$work/calibration" | sed "s|$work|WORK|g" | sha256sum
sha256sum < "$work/calibrated.toml"
digest_folder "$work/calibration"
