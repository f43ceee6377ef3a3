"""A cloth competition observation folder built from a world scene (the
committed demo scene) gives, from Python and from `drape competition`, the
grasp `drape grasp` gives on the scene."""

import json

import numpy as np
import pytest

import drape


def pose_of(value):
    p, r = value["position_in_meters"], value["rotation_euler_xyz_in_radians"]
    return [p["x"], p["y"], p["z"], r["roll"], r["pitch"], r["yaw"]]


@pytest.mark.parametrize("holding", ["left", "right"])
def test_a_competition_folder_gives_the_grasp_of_drape_grasp(scene, look, garment, prediction, run_cli, tmp_path, holding):
    parked = np.eye(4)
    parked[:3, 3] = [0.8, 0.3, 1.0]
    folder = tmp_path / "observation"
    drape.write_competition(folder, look, holding=holding, other_tcp=parked)
    read, left_tcp, right_tcp = drape.read_competition(folder, holding=holding)
    np.testing.assert_allclose(read.world_from_grip, look.world_from_grip, atol=1e-12)
    held_tcp = left_tcp if holding == "left" else right_tcp
    np.testing.assert_allclose(drape.grip_of_tcp(held_tcp), look.world_from_grip, atol=1e-12)

    est, plan = drape.competition(folder, garment, holding=holding, prediction=prediction)
    run_cli("grasp", "--scene", scene, "--out", tmp_path / "grasp")
    theirs = json.loads((tmp_path / "grasp" / "grasp_pose.json").read_text())
    ours = json.loads((folder / "grasp" / "grasp_pose.json").read_text())
    assert pose_of(ours) == pytest.approx(pose_of(theirs), abs=1e-6)
    assert (folder / "grasp" / "grasp.json").exists() and (folder / "grasp" / "estimate.json").exists()

    run_cli("competition", "--observation", folder, "--garment", scene / "garment.json",
            "--holding", holding, "--out", tmp_path / "cli")
    cli = json.loads((tmp_path / "cli" / "grasp_pose.json").read_text())
    assert pose_of(cli) == pytest.approx(pose_of(ours), abs=1e-9)


def test_the_tcp_closes_its_jaws_along_its_x():
    # A TCP pointing down, its X along the world's Y: the grip frame's +Y
    # (the jaws' closing direction) is the world's Y, +Z down, same origin.
    tcp = np.eye(4)
    tcp[:3, :3] = np.column_stack([[0, 1, 0], [1, 0, 0], [0, 0, -1]])
    tcp[:3, 3] = [0.1, 0.2, 1.5]
    grip = drape.grip_of_tcp(tcp)
    np.testing.assert_allclose(grip[:3, 1], [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(grip[:3, 2], [0, 0, -1], atol=1e-12)
    np.testing.assert_allclose(grip[:3, 3], tcp[:3, 3])
    assert drape.TCP_FROM_GRIP_TURN_RAD == pytest.approx(-np.pi / 2)
