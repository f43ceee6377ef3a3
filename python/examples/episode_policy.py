"""An episode in the simulated cell driven by a policy written in Python:
look, estimate, plan, then the policy decides what the second gripper does;
after each grasp the verdict says whether it holds what was planned. The
truth is read only to print how it went.

    python3 python/examples/episode_policy.py --hold node:10 --rounds 3
"""

import argparse

import numpy as np

import drape


def policy(estimate, plan):
    """A user's policy: grasp when the estimate is confident enough and the
    plan's approach is clear of the first gripper, else turn the garment
    and look again. Returns ("grasp", plan) or ("turn", degrees)."""
    if plan is not None and estimate.confidence >= 0.2 and plan.checks.clear_of_first_gripper:
        return ("grasp", plan)
    return ("turn", -45.0)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hold", default="node:10")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--edge", type=float, default=0.025, help="the cloth mesh's edge, metres")
    args = ap.parse_args()

    garment = drape.garment("pullover")
    cell = drape.Cell(garment, args.hold, seed=args.seed, edge=args.edge)
    prediction = drape.predict(garment.measured(seed=args.seed))
    for round_ in range(1, args.rounds + 1):
        look = cell.observe()
        est = drape.estimate_look(look, prediction)
        try:
            plan = drape.plan_grasp(est)
        except drape.DrapeError as e:
            print(f"round {round_}: no plan ({e})")
            plan = None
        action = policy(est, plan)
        print(f"round {round_}: estimated {est.held} ({est.confidence:.2f}); policy: {action[0]}")
        if action[0] == "turn":
            cell.turn(action[1])
            continue
        # Pre-grasp, grasp, close: the plan's poses, as a robot would move.
        cell.move_gripper("second", plan.pose("world_from_pre_grasp"))
        cell.move_gripper("second", plan.pose("world_from_grasp"))
        caught = cell.close("second")
        if not caught:
            print("  closed on air; opening and looking again")
            cell.open("second")
            continue
        verdict = drape.verify(cell.observe(), est, plan)
        print(f"  verdict: {verdict.decision} ({verdict.reason})")
        truth = cell.truth()
        grip = cell.gripper_pose("second")[:3, 3]
        nodes = np.array(truth["nodes"])
        nearest = int(np.argmin(np.linalg.norm(nodes - grip, axis=1))) + 1
        print(f"  truth: the second gripper is nearest node {nearest}; planned node {plan.node}")
        if verdict.decision == "confirmed":
            break
        cell.open("second")
    print(f"robot time {cell.clock_s:.1f} s")


if __name__ == "__main__":
    main()
