"""A scene in the simulated cell, the estimate and the grasp from Python,
plotted with matplotlib (saved as a PNG; without matplotlib the figure is
skipped and the answers printed).

    python3 python/examples/grasp_plot.py --hold node:10 --out grasp.png
"""

import argparse

import numpy as np

import drape


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hold", default="node:10", help="where the first gripper holds (node:N, mid:N-M)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--edge", type=float, default=0.025, help="the cloth mesh's edge, metres (0.015 finest)")
    ap.add_argument("--out", default="grasp.png")
    args = ap.parse_args()

    garment = drape.garment("pullover")
    cell = drape.Cell(garment, args.hold, seed=args.seed, edge=args.edge)
    look = cell.observe()
    # The vision module knows the garment as a tape measure gives it.
    prediction = drape.predict(garment.measured(seed=args.seed))
    est = drape.estimate(
        look.left, look.right, look.rig, look.world_from_grip, prediction,
        depth_left=look.depth_left, depth_right=look.depth_right,
    )
    truth = cell.truth()
    print(f"held {args.hold} (truth), estimated {est.held}, confidence {est.confidence:.2f}: {est.decision.reason}")
    try:
        plan = drape.plan_grasp(est)
    except drape.DrapeError as e:
        print(f"no grasp: {e}")
        plan = None
    if plan is not None:
        p = plan.pose("world_from_grasp")[:3, 3]
        print(f"grasp {plan.target.kind} {plan.target.to_dict().get('part', '')} at {np.round(p, 3)} m")

    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no figure (python3 -m pip install matplotlib)")
        return
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4))
    for k, (ax, image) in enumerate(zip(axes, [look.left, look.right])):
        ax.imshow(image)
        ax.set_title(["left", "right"][k])
        ax.axis("off")
        # The truth's shoulders, projected (the vision module never sees them).
        for part in ("left_shoulder", "right_shoulder"):
            at = truth["parts"].get(part, {}).get("world")
            if at is not None:
                px = look.rig.project(np.array([at]))[k][0]
                ax.plot(*px, "w+", ms=10, label="true shoulder" if part == "left_shoulder" else None)
        if plan is not None:
            u, v = plan.pixels[k]
            ax.plot(u, v, "o", mfc="none", mec="lime", ms=12, mew=2, label="grasp")
            # The approach (grasp Z) drawn 10 cm long.
            pose = plan.pose("world_from_grasp")
            tip = pose[:3, 3] + 0.1 * pose[:3, 2]
            a, b = (look.rig.project(np.array([pose[:3, 3], tip]))[k])
            ax.plot([a[0], b[0]], [a[1], b[1]], "-", color="lime")
    axes[0].legend(loc="lower left", fontsize=8)
    fig.suptitle(f"held at {args.hold}; estimated {est.held} ({est.confidence:.2f})")
    fig.tight_layout()
    fig.savefig(args.out, dpi=90)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
