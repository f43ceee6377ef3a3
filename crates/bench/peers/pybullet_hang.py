"""The `hang` task in PyBullet (PyPI `pybullet`): a mass-spring soft body loaded from the grid
as an OBJ, its corner node anchored to the world.

    python3 pybullet_hang.py [NX NY] [DT]

PyBullet's soft bodies offer no mass-proportional damping, only spring damping (relative
velocity), so this peer damps differently from the others.
"""
import os
import sys
import tempfile
import time

import numpy as np
import pybullet as pb

import task

nx, ny = (int(a) for a in sys.argv[1:3]) if len(sys.argv) > 2 else (21, 29)
dt = float(sys.argv[3]) if len(sys.argv) > 3 else 1.0 / 240.0
obj = os.path.join(tempfile.gettempdir(), f"drape_hang_{nx}x{ny}_{os.getpid()}.obj")
rest = task.write_obj(obj, nx, ny)
edges = task.grid_edges(nx, ny)

pb.connect(pb.DIRECT)
pb.resetSimulation(pb.RESET_USE_DEFORMABLE_WORLD)
pb.setGravity(0, 0, -task.GRAVITY)
pb.setTimeStep(dt)
body = pb.loadSoftBody(
    obj, basePosition=[0, 0, 0], scale=1.0, mass=task.MASS,
    useNeoHookean=0, useMassSpring=1, useBendingSprings=1,
    springElasticStiffness=task.MEMBRANE_STIFFNESS, springDampingStiffness=0.05,
    springDampingAllDirections=1, springBendingStiffness=0.05,
    useSelfCollision=0, frictionCoeff=0.5, useFaceContact=0, collisionMargin=0.002,
)
os.remove(obj)


def nodes():
    return np.array(pb.getMeshData(body, -1, flags=pb.MESH_DATA_SIMULATION_MESH)[1])


# Bullet may reorder the OBJ's vertices: find each grid vertex's node.
distance = ((nodes()[:, None, :] - rest[None, :, :]) ** 2).sum(-1)
node_of = distance.argmin(0)
if distance.min(0).max() > 1e-10:
    raise SystemExit("could not match the grid's vertices to bullet's nodes")
pb.createSoftBodyAnchor(body, int(node_of[0]), -1, -1)

steps_per_check = max(1, round(task.CHECK_S / dt))
watch, steps, settled, sim_s = task.RestWatch(), 0, False, 0.0
previous = nodes()[node_of]
start = time.perf_counter()
while sim_s < task.T_MAX and not settled:
    for _ in range(steps_per_check):
        pb.stepSimulation()
    steps += steps_per_check
    sim_s += steps_per_check * dt
    current = nodes()[node_of]
    settled = watch.at_rest(
        np.linalg.norm(current - previous, axis=1).max() / (steps_per_check * dt)
    )
    previous = current
wall = time.perf_counter() - start
task.result(
    "pybullet-massspring", nx, ny, wall, sim_s, steps, settled, previous, rest, edges,
    dt=dt, ms_per_step=1e3 * wall / steps,
)
