"""The estimate and the grasp from Python equal the CLI's on the same
scene, and read like its files."""

import json

import numpy as np
import pytest

import drape


def estimate_of(look, prediction, **kw):
    return drape.estimate(look.left, look.right, look.rig, look.world_from_grip, prediction, **kw)


def test_the_estimate_from_arrays_is_the_clis_on_the_same_scene(scene, look, prediction, run_cli, tmp_path):
    ours = estimate_of(look, prediction)
    run_cli("estimate", "--scene", scene, "--out", tmp_path / "estimate")
    theirs = json.loads((tmp_path / "estimate" / "estimate.json").read_text())
    mine = ours.to_dict()
    assert mine["format"] == theirs["format"] == "drape.estimate/1"
    for key in ["state", "held", "index", "mirrored", "reason", "next"]:
        assert mine["decision"][key] == theirs["decision"][key], key
    assert mine["decision"]["confidence"] == pytest.approx(theirs["decision"]["confidence"], abs=1e-12)
    for view in ["left", "right"]:
        a, b = mine["views"][view]["candidates"], theirs["views"][view]["candidates"]
        assert [c["held"] for c in a] == [c["held"] for c in b]
        assert [c["r"] for c in a] == pytest.approx([c["r"] for c in b], abs=1e-12)
    # The record reads as the file does.
    assert ours.decision.held == ours.held == theirs["decision"]["held"]


def test_bgr_arrays_straight_from_opencv_give_the_same_estimate(look, prediction):
    rgb = estimate_of(look, prediction)
    bgr = drape.estimate(
        look.left[:, :, ::-1], look.right[:, :, ::-1], look.rig, look.world_from_grip, prediction, bgr=True
    )
    assert bgr.held == rgb.held
    assert bgr.confidence == rgb.confidence
    # Read as RGB, the swapped channels are another picture.
    assert not np.array_equal(look.left[:, :, ::-1], look.left)


def test_the_grasp_from_python_is_the_clis(scene, look, prediction, run_cli, tmp_path):
    plan = drape.plan_grasp(estimate_of(look, prediction))
    run_cli("grasp", "--scene", scene, "--out", tmp_path / "grasp")
    theirs = json.loads((tmp_path / "grasp" / "grasp.json").read_text())
    assert plan.target.to_dict() == theirs["target"]
    for pose in ["world_from_grasp", "world_from_pre_grasp", "world_from_goal"]:
        # The same to rounding (the registration sums in parallel).
        np.testing.assert_allclose(plan.pose(pose), np.array(theirs[pose]["matrix"]), rtol=0, atol=1e-9)
        np.testing.assert_array_equal(np.array(plan[pose].matrix), plan.pose(pose))
    competition = json.loads((tmp_path / "grasp" / "grasp_pose.json").read_text())
    plan.write_competition(tmp_path / "ours.json")
    ours = json.loads((tmp_path / "ours.json").read_text())
    for group in competition:
        assert ours[group] == pytest.approx(competition[group], abs=1e-9), group


def test_depth_and_masks_are_taken_and_recorded(look, prediction):
    h, w = look.left.shape[:2]
    depth = np.full((h, w), 2.0, dtype=np.float32)
    depth[:10] = 0.0  # a driver's "no reading"
    mask = np.zeros((h, w), dtype=bool)
    mask[100:400, 200:450] = True
    est = estimate_of(look, prediction, depth_left=depth, mask_left=mask, mask_right=mask.astype(np.uint8))
    assert est.inputs.depth.to_dict() == {"left": True, "right": False}
    assert est.inputs.masks.to_dict() == {"left": True, "right": True}
    assert est.look.depth_left[0, 0] != est.look.depth_left[0, 0]  # NaN
    assert est.look.depth_left[200, 300] == 2.0


def test_figures_are_the_clis_files(look, prediction):
    est = estimate_of(look, prediction)
    figures = est.figures()
    assert "overlay_left.png" in figures
    assert figures["overlay_left.png"].dtype == np.uint8
    left, right = drape.plan_grasp(est).figures()
    assert left.shape == look.left.shape and right.shape == look.right.shape
