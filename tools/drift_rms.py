#!/usr/bin/env python3
"""The drift study of docs/figures.md: per hold, the RMS distance at the garment's 20 nodes
between the new cell's shapes and the old path's, beside the old path's own spread when its
start is moved by 1 mm (the cell's chaos), after the hold, a 0.7 m carry and a hand-over.

In a folder holding, per hold and material TAG (e.g. node10_stiff), the JSON lines of
`cargo run --release -p drape-bench --example carry -- HOLD MATERIAL`:
  new_TAG.jsonl     HOLD MATERIAL 0
  old_TAG.jsonl     HOLD MATERIAL 0 every-newton
  old1mm_TAG.jsonl  HOLD MATERIAL 1 every-newton
run `python3 tools/drift_rms.py FOLDER`. It prints each hold's distances and wall times, then
per stage the median and 90th percentile (nearest rank) of both distributions.
"""
import glob
import json
import math
import os
import sys

STAGES = ["hold", "carry_0.7m", "release_settle"]


def load(path):
    stages = {}
    for line in open(path):
        line = line.strip()
        if line.startswith("{"):
            record = json.loads(line)
            stages[record["stage"]] = record
    return stages


def rms(a, b):
    return math.sqrt(sum(sum((x - y) ** 2 for x, y in zip(p, q)) for p, q in zip(a, b)) / len(a))


def quantile(values, f):
    values = sorted(values)
    return values[min(len(values) - 1, max(0, math.ceil(f * len(values)) - 1))]


def main(folder):
    tags = sorted(os.path.basename(p)[4:-6] for p in glob.glob(os.path.join(folder, "new_*.jsonl")))
    drift = {s: [] for s in STAGES}
    chaos = {s: [] for s in STAGES}
    for tag in tags:
        runs = [os.path.join(folder, f"{kind}_{tag}.jsonl") for kind in ("new", "old", "old1mm")]
        if not all(os.path.exists(p) for p in runs):
            continue
        new, old, moved = (load(p) for p in runs)
        for s in STAGES:
            if s in new and s in old and s in moved:
                d, c = rms(new[s]["nodes"], old[s]["nodes"]), rms(moved[s]["nodes"], old[s]["nodes"])
                drift[s].append(d)
                chaos[s].append(c)
                print(f"{tag:16s} {s:15s} new-old {100 * d:6.2f} cm  old moved 1 mm {100 * c:6.2f} cm  "
                      f"wall new {new[s]['wall_s']:6.1f} s old {old[s]['wall_s']:6.1f} s "
                      f"old moved {moved[s]['wall_s']:6.1f} s")
    for s in STAGES:
        if drift[s]:
            print(f"{s:15s} n={len(drift[s])}: new-old median {100 * quantile(drift[s], 0.5):.2f} "
                  f"p90 {100 * quantile(drift[s], 0.9):.2f} cm; old moved 1 mm median "
                  f"{100 * quantile(chaos[s], 0.5):.2f} p90 {100 * quantile(chaos[s], 0.9):.2f} cm")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else ".")
