#!/usr/bin/env python3
"""Refit the confidence temperature (`EstimateParams::confidence_temperature`).

    python3 tools/fit_confidence.py DIR [JOBS] [MODEL]

Makes tuning scenes in DIR with the release build (`cargo build --release`
first): the benchmark's 59 holds (`examples/hold list`) in both materials,
seeded 5001 on (soft 5101 on), apart from `drape bench paper`'s 1001 on (the
seed sets the garment's measured sizes and the sensor noise). Each is held
after the garment lay ruffled on the table (`drape scene --ruffle`, seeded
alike), so its hanging shape is not the benchmark's: the scenes are held
out. Each has the benchmark's further look (`--turn -45`). Runs
`drape estimate --model MODEL` (default spring; or cloth) on each, with
every look, then recomputes the decision's confidence from each
`estimate.json` at a range of temperatures and prints the log loss and Brier
score of the decisions' rightness (the paper's rule: within half an edge of
the held point). Scenes already in DIR are kept. The recomputation must match
the estimator's own confidence; the script checks it does at the current
temperature. The extended procedure also ranks by the same posterior, so the
temperature shapes the decisions too; the fit scores the decisions made at the
current one.
"""

import concurrent.futures
import glob
import json
import math
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DRAPE = os.path.join(ROOT, "target/release/drape")
HOLD = os.path.join(ROOT, "target/release/examples/hold")
# The estimator's default temperature, which the recomputation must reproduce.
CURRENT = 0.25
# `EstimateParams::edge_depth_weight`: R per metre of stereo edge depth error.
EDGE_DEPTH_WEIGHT = 10.0
TEMPERATURES = (0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.6, 1.0)


def parse(spec):
    kind, value = spec.split(":")
    if kind == "node":
        return ("node", int(value))
    return ("mid", tuple(sorted(map(int, value.split("-")))))


def within_half_edge(a, b):
    """`HoldSpec::within_half_edge`."""
    a, b = parse(a), parse(b)
    if a[0] == "node" and b[0] == "mid":
        return a[1] in b[1]
    if a[0] == "mid" and b[0] == "node":
        return b[1] in a[1]
    return a == b


# `drape_world::scene::LOOK_TURN_DEG`, the benchmark's further look.
TURN_DEG = -45


def make_scene(job):
    out, material, hold, seed, model = job
    if not (os.path.exists(os.path.join(out, "look_2", "grip.json"))
            and (json.load(open(os.path.join(out, "truth.json"))).get("ruffle") or {}).get("seed")
            == seed):
        garment = os.path.join(os.path.dirname(os.path.dirname(out)), "pullover.json")
        subprocess.run(
            [DRAPE, "scene", "--garment", garment, "--hold", hold, "--material", material,
             "--seed", str(seed), "--ruffle", str(seed), "--turn", str(TURN_DEG),
             "--out", out],
            check=True, capture_output=True)
    subprocess.run([DRAPE, "estimate", "--scene", out, "--model", model,
                    "--out", os.path.join(out, "estimate_" + model)],
                   check=True, capture_output=True)
    return out, model


def load(job):
    """The states' summed R less the edge depth penalty (as `summed_r` sums
    them), the decision and the truth."""
    scene, model = job
    estimate = json.load(open(os.path.join(scene, "estimate_" + model, "estimate.json")))
    # The states scored, before the consistency check dropped any.
    def kept(c):
        return c["dropped"] is None or c["consistency"] is not None
    def score(c):
        return c["r"] - EDGE_DEPTH_WEIGHT * (c.get("edge_depth_error_m") or 0.0)
    views = [v for v in estimate["views"].values() if any(kept(c) for c in v["candidates"])]
    summed, held_of = {}, {}
    for view in views:
        for c in view["candidates"]:
            if kept(c):
                entry = summed.setdefault((c["index"], c["mirrored"]), [0.0, 0])
                entry[0] += score(c)
                entry[1] += 1
                held_of[c["index"]] = c["held"]
    # States in every view of the first look; further looks add their R.
    summed = {k: e for k, e in summed.items() if e[1] == max(len(views), 1)}
    for look in estimate.get("further_looks", []):
        for view in look.values():
            for c in view["candidates"]:
                key = (c["index"], c["mirrored"])
                if c["dropped"] is None and key in summed:
                    summed[key][0] += score(c)
    by_state = {}
    # The direct state first; its depth mirror must beat it by more than rounding.
    for (index, _), (r, n) in sorted(summed.items()):
        if r > by_state.get(index, -math.inf) + 1e-9:
            by_state[index] = r
    decision = estimate["decision"]
    truth = json.load(open(os.path.join(scene, "truth.json")))["held"]["spec"]
    decided = decision["held"]
    return {
        "by_state": [(held_of[i], r) for i, r in by_state.items()],
        "decided": decided,
        "confidence": decision["confidence"],
        "right": decided is not None and within_half_edge(decided, truth),
        "material": json.load(open(os.path.join(scene, "garment.json")))["material"],
    }


def confidence(scene, temperature):
    """`hold_posterior` of the decided hold: the softmax weight of the states
    held within half an edge of it."""
    decided = scene["decided"]
    if decided is None or not scene["by_state"]:
        return 0.0
    top = max(r for _, r in scene["by_state"])
    weights = [(h, math.exp((r - top) / temperature)) for h, r in scene["by_state"]]
    right = sum(w for h, w in weights if within_half_edge(h, decided))
    return right / sum(w for _, w in weights)


def scores(scenes, temperature):
    log_loss = brier = 0.0
    for s in scenes:
        p = min(max(confidence(s, temperature), 1e-6), 1 - 1e-6)
        y = 1.0 if s["right"] else 0.0
        log_loss -= y * math.log(p) + (1 - y) * math.log(1 - p)
        brier += (p - y) ** 2
    return log_loss / len(scenes), brier / len(scenes)


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    out = sys.argv[1]
    jobs_at_once = int(sys.argv[2]) if len(sys.argv) > 2 else 2
    model = sys.argv[3] if len(sys.argv) > 3 else "spring"
    os.makedirs(out, exist_ok=True)
    subprocess.run([DRAPE, "garment", "--style", "pullover", "--out",
                    os.path.join(out, "pullover.json")], check=True, capture_output=True)
    holds = subprocess.run([HOLD, "list"], check=True, capture_output=True, text=True).stdout.split()
    jobs = [(os.path.join(out, material, hold.replace(":", "_")), material, hold,
             5000 + offset + k, model)
            for material, offset in (("stiff", 0), ("soft", 100))
            for k, hold in enumerate(holds, start=1)]
    with concurrent.futures.ThreadPoolExecutor(jobs_at_once) as pool:
        scenes = [load(s) for s in pool.map(make_scene, jobs)]
    mismatch = max(abs(s["confidence"] - confidence(s, CURRENT)) for s in scenes)
    print(f"{len(scenes)} scenes; the confidence recomputed at {CURRENT} differs from the "
          f"estimator's by {mismatch:.1e} (not ~0: CURRENT or the rule is out of date)")
    for material in ("stiff", "soft", None):
        subset = [s for s in scenes if material in (None, s["material"])]
        right = sum(s["right"] for s in subset) / len(subset)
        print(f"{material or 'both'}: {len(subset)} scenes, {right:.2f} right, "
              f"a constant guess's Brier {right * (1 - right):.3f}")
        for t in TEMPERATURES:
            log_loss, brier = scores(subset, t)
            print(f"  temperature {t:<4}: log loss {log_loss:.3f}, Brier {brier:.3f}")


if __name__ == "__main__":
    main()
