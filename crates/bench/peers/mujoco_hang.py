"""The `hang` task in MuJoCo (PyPI `mujoco`): a flexcomp grid, its corner vertex pinned.

    python3 mujoco_hang.py [NX NY] [MODEL] [DT]

MODEL `fem` (default) gives the flex a membrane and bending element (`elasticity`, 1 mm thick);
`edge` makes its edges near-inextensible soft equality constraints instead. MuJoCo allows no
damping on a flex vertex's joints, so velocities are scaled by exp(-DAMPING dt) after each step.
"""
import sys
import time

import mujoco
import numpy as np

import task

nx, ny = (int(a) for a in sys.argv[1:3]) if len(sys.argv) > 2 else (21, 29)
model_kind = sys.argv[3] if len(sys.argv) > 3 else "fem"
dt = float(sys.argv[4]) if len(sys.argv) > 4 else 2e-3
thickness = 1e-3
if model_kind == "fem":
    flex_body = (
        f'<elasticity young="{task.MEMBRANE_STIFFNESS / thickness}" poisson="0.3" '
        f'thickness="{thickness}" elastic2d="both" damping="1e-3"/><edge equality="false"/>'
    )
    integrator = "discrete"
else:
    flex_body = '<edge equality="true" solref="0.005 1"/>'
    integrator = "implicitfast"

xml = f"""
<mujoco model="hang">
  <option timestep="{dt}" integrator="{integrator}" solver="CG" tolerance="1e-6"
          gravity="0 0 -{task.GRAVITY}"/>
  <size memory="200M"/>
  <worldbody>
    <flexcomp name="cloth" type="grid" dim="2" count="{nx} {ny} 1" radius="0.002"
              spacing="{task.W / (nx - 1)} {task.H / (ny - 1)} 0.01"
              pos="{task.W / 2} {task.H / 2} {task.Z0}" mass="{task.MASS}">
      <contact selfcollide="none" contype="0" conaffinity="0"/>
      {flex_body}
      <pin id="0"/>
    </flexcomp>
  </worldbody>
</mujoco>"""

model = mujoco.MjModel.from_xml_string(xml)
data = mujoco.MjData(model)
mujoco.mj_forward(model, data)
rest = data.flexvert_xpos.copy()
# The flex's structural edges are those along x or y in the flat grid.
flex_edges = model.flex_edge.reshape(-1, 2)
d = rest[flex_edges[:, 0]] - rest[flex_edges[:, 1]]
edges = flex_edges[(np.abs(d[:, 0]) < 1e-9) | (np.abs(d[:, 1]) < 1e-9)]

steps_per_check = max(1, round(task.CHECK_S / dt))
decay = np.exp(-task.DAMPING * dt)
watch, steps, settled = task.RestWatch(), 0, False
start = time.perf_counter()
while data.time < task.T_MAX and not settled:
    for _ in range(steps_per_check):
        mujoco.mj_step(model, data)
        data.qvel *= decay
    steps += steps_per_check
    # Each vertex has three slide joints: its speed is at most sqrt(3) times the largest.
    settled = watch.at_rest(np.abs(data.qvel).max() * np.sqrt(3.0))
wall = time.perf_counter() - start
task.result(
    f"mujoco-{model_kind}", nx, ny, wall, data.time, steps, settled,
    data.flexvert_xpos.copy(), rest, edges,
    dt=dt, integrator=integrator, mujoco=mujoco.__version__, ms_per_step=1e3 * wall / steps,
)
