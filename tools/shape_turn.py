#!/usr/bin/env python3
"""How the true state's predicted shape differs from the cloth's, in the grip frame.

    python3 tools/shape_turn.py DIR

DIR holds scene folders DIR/MATERIAL/HOLD (as `tools/fit_confidence.py` or
`drape bench paper --scenes` make them). For each scene the spring model's
prediction set of the scene's garment file is computed with the release build
(`drape predict`), and the true state's nodes are set against the cloth's
(`truth.json`, taken into the grip frame of `grip.json`: +Z down, +Y the cloth
normal at the grip, the view direction). Printed per material, medians over
the scenes:

- the spread (standard deviation) of the nodes across the view (X) and along
  it (Y), model and cloth;
- the turn about the vertical through the grip that best fits the model to
  the cloth (5° steps), counted within 45° of no turn, side on (45°-135°)
  and from behind (beyond 135°).

Where DIR/MATERIAL/twins.json exists (`drape bench paper --ceiling` keeps the
twin garment's shapes there), the same turn is counted for the twin against
the cloth at the node holds. This reads the world's ground truth: it is an
analysis of the model, not part of the vision module.
"""

import glob
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DRAPE = os.path.join(ROOT, "target/release/drape")


def rotation(xyzw):
    """The rotation matrix of a unit quaternion, rows."""
    x, y, z, w = xyzw
    return [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]


def cloth_in_grip(scene):
    """The cloth's nodes in the grip frame and the true hold."""
    grip = json.load(open(os.path.join(scene, "grip.json")))
    truth = json.load(open(os.path.join(scene, "truth.json")))
    r, p = rotation(grip["orientation_xyzw"]), grip["position"]
    # grip_from_world = Rᵀ (x − p)
    nodes = [[sum(r[k][j] * (q[k] - p[k]) for k in range(3)) for j in range(3)]
             for q in truth["nodes"]]
    return nodes, truth["held"]["spec"]


def rms(a, b):
    return math.sqrt(sum((u - v) ** 2 for p, q in zip(a, b) for u, v in zip(p, q)) / len(a))


def best_turn(cloth, shape):
    """The turn about the vertical (degrees, 0-180 either way) best fitting `shape` to `cloth`."""
    best = (math.inf, 0)
    for degrees in range(0, 360, 5):
        c, s = math.cos(math.radians(degrees)), math.sin(math.radians(degrees))
        turned = [[c * x - s * y, s * x + c * y, z] for x, y, z in shape]
        best = min(best, (rms(cloth, turned), degrees))
    return min(best[1], 360 - best[1])


def counts(turns):
    return (f"within 45° {sum(t <= 45 for t in turns)}, side on {sum(45 < t < 135 for t in turns)}, "
            f"from behind {sum(t >= 135 for t in turns)} of {len(turns)}")


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    root = sys.argv[1]
    with tempfile.TemporaryDirectory() as tmp:
        for material in ("stiff", "soft"):
            scenes = sorted(os.path.dirname(p)
                            for p in glob.glob(os.path.join(root, material, "*", "truth.json")))
            if not scenes:
                continue
            spread, turns, twin_turns = [], [], []
            twins_file = os.path.join(root, material, "twins.json")
            twins = json.load(open(twins_file))["holds"] if os.path.exists(twins_file) else None
            for k, scene in enumerate(scenes):
                out = os.path.join(tmp, f"{material}{k}")
                subprocess.run([DRAPE, "predict", "--garment", os.path.join(scene, "garment.json"),
                                "--holds", "nodes+midpoints", "--out", out],
                               check=True, capture_output=True)
                states = json.load(open(os.path.join(out, "prediction.json")))["states"]
                cloth, held = cloth_in_grip(scene)
                model = next(s["nodes"] for s in states if s["held"] == held)
                spread.append([statistics.pstdev(p[axis] for p in nodes)
                               for nodes in (model, cloth) for axis in (0, 1)])
                turns.append(best_turn(cloth, model))
                if twins is not None and held.startswith("node:"):
                    twin_turns.append(best_turn(cloth, twins[held]))
            m = [statistics.median(column) for column in zip(*spread)]
            print(f"{material}: {len(scenes)} scenes; spread across/along the view: "
                  f"model {m[0]:.3f}/{m[1]:.3f} m, cloth {m[2]:.3f}/{m[3]:.3f} m")
            print(f"  the cloth's turn against the model: {counts(turns)}")
            if twin_turns:
                print(f"  against the twin, node holds: {counts(twin_turns)}")


if __name__ == "__main__":
    main()
