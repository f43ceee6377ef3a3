"""Bad arguments raise ValueError naming the argument and the fault;
library errors raise DrapeError with the CLI's one line."""

import numpy as np
import pytest

import drape


def call(look, prediction, left=None, right=None, pose=None, **kw):
    return drape.estimate(
        look.left if left is None else left,
        look.right if right is None else right,
        look.rig,
        look.world_from_grip if pose is None else pose,
        prediction,
        **kw,
    )


def test_an_image_of_the_wrong_shape_or_dtype_is_refused(look, prediction):
    with pytest.raises(ValueError, match=r"left: expected an H×W×3 uint8 image, got shape \(480, 640\)"):
        call(look, prediction, left=look.left[:, :, 0])
    with pytest.raises(ValueError, match=r"right: expected an H×W×3 uint8 image, got dtype float32"):
        call(look, prediction, right=look.right.astype(np.float32))
    with pytest.raises(ValueError, match=r"left: expected a NumPy array .* got list"):
        call(look, prediction, left=[[0, 0, 0]])
    with pytest.raises(ValueError, match=r"the left image is 320x480 but the rig's left camera is 640x480"):
        call(look, prediction, left=np.ascontiguousarray(look.left[:, :320]))


def test_a_depth_map_or_mask_of_the_wrong_kind_is_refused(look, prediction):
    h, w = look.left.shape[:2]
    with pytest.raises(ValueError, match=r"depth_left: expected a depth map as float32 metres, got dtype uint16"):
        call(look, prediction, depth_left=np.full((h, w), 2000, dtype=np.uint16))
    with pytest.raises(ValueError, match=r"depth_right: expected a depth map of its image's shape \(480, 640\)"):
        call(look, prediction, depth_right=np.ones((h, w, 1), dtype=np.float32))
    with pytest.raises(ValueError, match=r"millimetres read as metres"):
        call(look, prediction, depth_left=np.full((h, w), 2000.0, dtype=np.float32))
    with pytest.raises(ValueError, match=r"mask_left: expected a mask .* got dtype float64"):
        call(look, prediction, mask_left=np.ones((h, w)))


def test_a_pose_that_is_not_rigid_or_not_in_metres_is_refused(look, prediction):
    pose = look.world_from_grip
    scaled = pose.copy()
    scaled[:3, :3] *= 1.1
    with pytest.raises(ValueError, match=r"world_from_grip: not a rigid transform: its rotation is not orthonormal"):
        call(look, prediction, pose=scaled)
    mirrored = pose.copy()
    mirrored[:3, 0] *= -1
    with pytest.raises(ValueError, match=r"reflection"):
        call(look, prediction, pose=mirrored)
    millimetres = pose.copy()
    millimetres[:3, 3] *= 1000
    with pytest.raises(ValueError, match=r"poses are in metres"):
        call(look, prediction, pose=millimetres)
    with pytest.raises(ValueError, match=r"world_from_grip: expected a 4×4 pose array, got shape \(3, 4\)"):
        call(look, prediction, pose=pose[:3])
    bottom = pose.copy()
    bottom[3, 0] = 0.5
    with pytest.raises(ValueError, match=r"the last row"):
        call(look, prediction, pose=bottom)


def test_an_unknown_style_size_material_model_or_procedure_is_refused(look, prediction):
    with pytest.raises(ValueError, match=r"jumper"):
        drape.garment("jumper")
    with pytest.raises(ValueError, match=r"trunk_widht_m"):
        drape.garment("pullover", {"trunk_widht_m": 0.5})
    with pytest.raises(ValueError, match=r"velvet"):
        drape.garment("pullover", material="velvet")
    with pytest.raises(ValueError, match=r"model \"finite-elements\": expected spring or cloth"):
        drape.predict(drape.garment("towel"), model="finite-elements")
    with pytest.raises(ValueError, match=r"procedure"):
        drape.estimate_look(look, prediction, procedure="fast")


def test_a_library_error_is_a_drape_error_with_the_clis_line(tmp_path, look, prediction):
    with pytest.raises(drape.DrapeError, match=r"^rig: cannot read .*nowhere\.json"):
        drape.load_rig(str(tmp_path / "nowhere.json"))
    with pytest.raises(drape.DrapeError, match=r"^competition: .* not a cloth competition observation folder: image_left.png is missing"):
        drape.competition(tmp_path, drape.garment("pullover"))
    (tmp_path / "g.json").write_text('{"format": "drape.garment/1", "style": "pullover", "sizes": {"trunk_width": 0.5}}')
    with pytest.raises(drape.DrapeError, match=r"^garment: .*g\.json"):
        drape.Garment.load(tmp_path / "g.json")
    # A message is one line.
    try:
        drape.load_rig(str(tmp_path / "nowhere.json"))
    except drape.DrapeError as e:
        assert "\n" not in str(e)
