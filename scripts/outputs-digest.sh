#!/usr/bin/env bash
# Digests of every output of every shipped scene, to compare two builds byte for byte
# (a refactoring must leave them unchanged). Timing fields are left out of summary.json.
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
