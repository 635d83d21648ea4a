#!/usr/bin/env python3
"""Joins plant OBJs into one model, side by side on a square grid, for BENCHMARKS.md's
stand-in for a large scanned plant (no maize scan ships with dropcast).

    python3 scripts/benchmarks/join_plants.py OUT.obj SPACING_M IN.obj...

Plant k goes to the k-th cell of the smallest square grid that holds them all, centred on
the origin; its organs are renamed `p{k}.{organ}`.
"""
import math
import sys


def main():
    out, spacing, inputs = sys.argv[1], float(sys.argv[2]), sys.argv[3:]
    side = math.ceil(math.sqrt(len(inputs)))
    lines, base = [], 0
    for k, path in enumerate(inputs):
        dx = (k % side - (side - 1) / 2) * spacing
        dy = (k // side - (side - 1) / 2) * spacing
        count = 0
        for line in open(path):
            word = line.split(maxsplit=1)[0] if line.strip() else ""
            if word == "v":
                x, y, z = map(float, line.split()[1:4])
                lines.append(f"v {x + dx} {y + dy} {z}")
                count += 1
            elif word in ("o", "g"):
                lines.append(f"{word} p{k + 1}.{line.split(maxsplit=1)[1].strip()}")
            elif word == "f":
                faces = [str(int(i.split("/")[0]) + base) for i in line.split()[1:]]
                lines.append("f " + " ".join(faces))
        base += count
    with open(out, "w") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
