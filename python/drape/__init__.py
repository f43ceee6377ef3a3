"""drape from Python: the vision module of a two-arm clothes-handling robot
(state estimation, grasp planning, verification) and its simulated cell.

The functions wrap drape's Rust libraries (not the CLI), in the extension
module ``drape._drape``; the estimate, the grasp plan and the verdict come
back as records whose fields are those of ``estimate.json``, ``grasp.json``
and the verdict's JSON (``est.decision.held``, ``plan.world_from_grasp.matrix``).

Images are H×W×3 uint8 arrays, RGB (``bgr=True`` for OpenCV's), depth maps
H×W float32 metres, poses 4×4 float arrays in metres. Bad arguments raise
``ValueError``; errors of the libraries raise :class:`DrapeError` with the
one-line message the CLI prints.

>>> import drape
>>> g = drape.garment("pullover")
>>> prediction = drape.predict(g)
>>> look = drape.read_scene("tests/data/scene_pullover_node10")
>>> est = drape.estimate(look.left, look.right, look.rig, look.world_from_grip, prediction)
>>> plan = drape.plan_grasp(est)
"""

from __future__ import annotations

from typing import Any, NamedTuple, Optional

from . import _drape
from ._drape import (
    TCP_FROM_GRIP_TURN_RAD,
    Cell,
    DrapeError,
    Garment,
    Look,
    Prediction,
    Rig,
    grip_of_tcp,
    load_rig,
    predict,
    read_competition,
    read_image,
    read_pose,
    read_scene,
    write_competition,
)

__all__ = [
    "TCP_FROM_GRIP_TURN_RAD",
    "Cell",
    "CompetitionResult",
    "DrapeError",
    "Estimate",
    "Garment",
    "GraspPlan",
    "Look",
    "Prediction",
    "Record",
    "Rig",
    "Verdict",
    "competition",
    "estimate",
    "estimate_look",
    "garment",
    "grip_of_tcp",
    "load_rig",
    "plan_grasp",
    "predict",
    "read_competition",
    "read_image",
    "read_pose",
    "read_scene",
    "verify",
    "write_competition",
]

__version__ = "0.1.0"


def _wrap(value: Any) -> Any:
    if isinstance(value, dict):
        return Record(value)
    if isinstance(value, list):
        return [_wrap(v) for v in value]
    return value


class Record:
    """A JSON object with attribute access: ``r.decision.held`` is
    ``r["decision"]["held"]``. ``to_dict()`` gives the plain JSON value."""

    __slots__ = ("_data",)

    def __init__(self, data: dict) -> None:
        object.__setattr__(self, "_data", data)

    def _fields(self) -> dict:
        return self._data

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):
            raise AttributeError(name)
        fields = self._fields()
        try:
            return _wrap(fields[name])
        except KeyError:
            raise AttributeError(
                f"{type(self).__name__} has no field {name!r} (fields: {', '.join(fields)})"
            ) from None

    def __getitem__(self, name: str) -> Any:
        return _wrap(self._fields()[name])

    def __contains__(self, name: str) -> bool:
        return name in self._fields()

    def __dir__(self):
        return list(self._fields()) + [n for n in type(self).__dict__ if not n.startswith("_")]

    def keys(self):
        """The field names."""
        return self._fields().keys()

    def to_dict(self) -> dict:
        """The JSON value, as ``json.load`` gives it."""
        return self._fields()

    def __repr__(self) -> str:
        return f"{type(self).__name__}({', '.join(self._fields())})"


class _Lazy(Record):
    """A record over a Rust object whose JSON is made on first use (the
    estimate's candidates make a large one, which a robot loop rarely
    reads)."""

    __slots__ = ("_raw",)

    def __init__(self, raw: Any) -> None:
        object.__setattr__(self, "_raw", raw)
        object.__setattr__(self, "_data", None)

    def _fields(self) -> dict:
        if self._data is None:
            import json

            object.__setattr__(self, "_data", json.loads(self._raw._json()))
        return self._data


class Estimate(_Lazy):
    """Section IV's state estimate, with the fields of ``estimate.json``
    (``format``, ``procedure``, ``decision``, ``views``, ``further_looks``,
    ``timing_s``, ``warnings``, ``inputs``)."""

    __slots__ = ()

    @property
    def held(self) -> Optional[str]:
        """The hold decided (``node:N``, ``mid:N-M``), or None."""
        return self._raw.held

    @property
    def confidence(self) -> float:
        """The decision's confidence, 0 to 1."""
        return self._raw.confidence

    @property
    def seconds(self) -> float:
        """Seconds the library's estimate took."""
        return self._raw.seconds

    @property
    def look(self) -> Look:
        """The look it was made from."""
        return self._raw.look

    @property
    def prediction(self) -> Prediction:
        """The prediction set it was made with."""
        return self._raw.prediction

    def figures(self) -> dict:
        """The CLI's figures of the estimate (``overlay_left.png``, …): file
        name to H×W×3 uint8 image."""
        return self._raw.figures()

    def __repr__(self) -> str:
        return f"Estimate(held={self.held!r}, confidence={self.confidence:.2f})"


class GraspPlan(_Lazy):
    """Section V's grasp plan, with the fields of ``grasp.json``
    (``target``, ``pixels``, ``point_in_world``, ``depth``, ``mirror``,
    ``model_frame``, ``corrected_frame``, ``correction``,
    ``world_from_grasp``, ``world_from_pre_grasp``, ``world_from_goal``,
    ``uncertainty``, ``checks``, ``timing_s``, ``inputs``)."""

    __slots__ = ()

    def pose(self, name: str = "world_from_grasp"):
        """``world_from_grasp``, ``world_from_pre_grasp`` or
        ``world_from_goal`` as a 4×4 array, metres."""
        return self._raw.pose(name)

    def competition_pose(self):
        """The grasp in the cloth competition's convention, 4×4."""
        return self._raw.competition_pose()

    def write_competition(self, path) -> None:
        """Writes the competition's ``grasp_pose.json``."""
        self._raw.write_competition(path)

    def figures(self):
        """The grasp frame drawn on both images: (left, right)."""
        return self._raw.figures()

    @property
    def node(self) -> Optional[int]:
        """The grasped node (1-based), or None for the lowest point."""
        return self._raw.node

    def __repr__(self) -> str:
        p = self._raw.pose("world_from_grasp")[:3, 3]
        return f"GraspPlan(node={self.node}, at=({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}) m)"


class Verdict(Record):
    """Section VI's verdict: the expected look against the one observed
    (``decision``: confirmed, rejected or unsure, ``why``, per view the
    overlap and outline distance)."""

    __slots__ = ()


class CompetitionResult(NamedTuple):
    """What :func:`competition` made: the estimate and the grasp plan."""

    estimate: Estimate
    plan: GraspPlan


def garment(style: str, sizes: Optional[dict] = None, material: str = "stiff") -> Garment:
    """A garment of ``style`` (pullover, tshirt, trousers, towel); sizes
    (metres, by name: ``trunk_width_m=0.5``, …) not given take an adult's
    defaults; ``material`` a preset (stiff, soft, tshirt-knit, sweater-knit,
    trousers-woven)."""
    return Garment(style, sizes, material)


def estimate(
    left,
    right,
    rig: Rig,
    world_from_grip,
    prediction: Prediction,
    *,
    bgr: bool = False,
    depth_left=None,
    depth_right=None,
    mask_left=None,
    mask_right=None,
    procedure: str = "extended",
) -> Estimate:
    """Section IV on one stereo pair: which state the garment hangs in and
    the next point to hold (see the module docs for the arrays)."""
    return Estimate(
        _drape.estimate(
            left,
            right,
            rig,
            world_from_grip,
            prediction,
            bgr=bgr,
            depth_left=depth_left,
            depth_right=depth_right,
            mask_left=mask_left,
            mask_right=mask_right,
            procedure=procedure,
        )
    )


def estimate_look(look: Look, prediction: Prediction, *, procedure: str = "extended") -> Estimate:
    """Section IV on a :class:`Look` (from the cell, a scene folder or a
    competition folder)."""
    return Estimate(_drape.estimate_look(look, prediction, procedure=procedure))


def plan_grasp(estimate: Estimate, *, jaw_depth: Optional[float] = None) -> GraspPlan:
    """Section V on an estimate: where the second gripper takes the
    garment, the pre-grasp and the goal poses."""
    return GraspPlan(_drape.plan_grasp(estimate._raw, jaw_depth=jaw_depth))


def verify(look: Look, estimate: Estimate, plan: GraspPlan, world_from_second=None) -> Verdict:
    """Section VI: whether ``look``, taken after the second gripper closed
    at ``world_from_second`` (default the plan's grasp pose), shows the
    garment held as expected."""
    return Verdict(_drape.verify(look, estimate._raw, plan._raw, world_from_second))


def competition(
    dir,
    garment: Garment,
    *,
    holding: str = "left",
    prediction: Optional[Prediction] = None,
    out=None,
    jaw_depth: Optional[float] = None,
) -> CompetitionResult:
    """What ``drape competition`` does, in one call: reads a cloth
    competition observation folder (the ``holding`` arm's TCP as the first
    gripper), estimates, plans, and writes ``estimate.json``,
    ``grasp.json`` and the competition's ``grasp_pose.json`` into ``out``
    (default ``DIR/grasp``; ``out=False`` writes nothing)."""
    est, plan = _drape.competition(
        dir, garment, holding=holding, prediction=prediction, out=out, jaw_depth=jaw_depth
    )
    return CompetitionResult(Estimate(est), GraspPlan(plan))
