"""The simulated cell from Python: a garment hung at a hold, its looks, the
grippers' poses round-tripped, the truth."""

import numpy as np
import pytest

import drape


@pytest.fixture(scope="module")
def cell():
    # A towel on a coarse mesh and small images: seconds, not a minute.
    return drape.Cell(drape.garment("towel"), "node:1", edge=0.04, size=(160, 120), seed=3)


def test_a_look_is_the_cells_images_rig_and_first_grip(cell):
    look = cell.observe()
    assert look.left.shape == (120, 160, 3) and look.left.dtype == np.uint8
    assert look.depth_left is not None and look.depth_left.dtype == np.float32
    np.testing.assert_array_equal(look.world_from_grip, cell.gripper_pose("first"))
    np.testing.assert_array_equal(look.rig.world_from_left, cell.rig.world_from_left)
    assert cell.holds("first") and not cell.holds("second")


def test_the_cell_round_trips_a_pose(cell):
    assert cell.gripper_pose("second") is None
    before = cell.clock_s
    target = np.eye(4)
    target[:3, :3] = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    target[:3, 3] = [0.5, -0.4, 1.1]
    cell.move_gripper("second", target)
    np.testing.assert_allclose(cell.gripper_pose("second"), target, atol=1e-12)
    assert cell.clock_s > before
    # Closing on air catches nothing and leaves it open where it was.
    assert cell.close("second") is False
    np.testing.assert_allclose(cell.gripper_pose("second"), target, atol=1e-12)


def test_the_truth_says_where_the_garment_is_held(cell):
    truth = cell.truth()
    grip = cell.gripper_pose("first")
    assert truth["held"]["nearest_node"] == 1
    nodes = np.array(truth["nodes"])
    assert np.min(np.linalg.norm(nodes - grip[:3, 3], axis=1)) < 0.05


def test_a_copy_goes_on_apart(cell):
    other = cell.copy()
    other.turn(30)
    assert not np.allclose(other.gripper_pose("first"), cell.gripper_pose("first"))


def test_bad_cell_arguments_are_refused(cell):
    with pytest.raises(ValueError, match=r"hand \"third\""):
        cell.holds("third")
    with pytest.raises(ValueError, match=r"hold \"corner\" is not node:N, mid:N-M or uv:U,V"):
        drape.Cell(drape.garment("towel"), "corner")
    with pytest.raises(ValueError, match=r"not a rigid transform"):
        cell.move_gripper("second", np.eye(4) * 2)
