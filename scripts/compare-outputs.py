#!/usr/bin/env python3
"""Runs two dropcast binaries on every shipped scene and compares their output folders
file by file: the same files with the same bytes, but for summary.json's timing and
`run_settings`, and for what only the newer one may write (provenance.json,
resolved_scene.toml), which names the build and the call. Exits 1 on a difference.

    scripts/compare-outputs.py OLD_DROPCAST NEW_DROPCAST [DROPLETS]
"""

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

TIMING = ("wall_time_s", "droplets_per_s", "threads", "run_settings")
PROVENANCE = {"provenance.json", "resolved_scene.toml", ".dropcast-output"}


def summary(path):
    return {k: v for k, v in json.loads(path.read_bytes()).items() if k not in TIMING}


def main():
    old, new = sys.argv[1], sys.argv[2]
    droplets = sys.argv[3] if len(sys.argv) > 3 else "20000"
    scenes = sorted((Path(__file__).resolve().parents[1] / "scenes").glob("*.toml"))
    differences = 0
    with tempfile.TemporaryDirectory() as work:
        for scene in scenes:
            outs = []
            for tag, exe in (("old", old), ("new", new)):
                out = Path(work) / f"{tag}-{scene.stem}"
                run = subprocess.run([exe, "run", str(scene), "--droplets", droplets, "--out", str(out)], capture_output=True)
                outs.append((out, run.returncode))
            (a, ra), (b, rb) = outs
            if ra != rb or ra != 0:
                print(f"{scene.stem}: exit {ra} and {rb}")
                differences += ra != rb
                continue
            files_a = set(os.listdir(a)) - PROVENANCE
            files_b = set(os.listdir(b)) - PROVENANCE
            if files_a != files_b:
                print(f"{scene.stem}: files {sorted(files_a ^ files_b)}")
                differences += 1
            for name in sorted(files_a & files_b):
                same = (
                    summary(a / name) == summary(b / name)
                    if name == "summary.json"
                    else (a / name).read_bytes() == (b / name).read_bytes()
                )
                if not same:
                    print(f"{scene.stem}: {name} differs")
                    differences += 1
            print(f"{scene.stem}: {len(files_a & files_b)} files compared", flush=True)
    print(f"{differences} differences")
    sys.exit(1 if differences else 0)


if __name__ == "__main__":
    main()
