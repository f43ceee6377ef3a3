"""The `hang` benchmark's task, for the peer simulators (BENCHMARKS.md, protocol `hang`).

A rectangle of cloth, W x H metres on an nx x ny vertex grid, mass M, lies flat at height Z0
with vertex 0 (a corner) pinned. Gravity pulls the rest down; velocities decay at DAMPING per
second. A run ends when the fastest vertex has stayed under V_REST for REST_CHECKS checks in a
row (one check every CHECK_S simulated seconds), or at T_MAX simulated seconds.

`drape bench hang` runs the same task in drape's own cloth and reads each peer's one result
line: a JSON object printed by `result`.
"""
import json
import os

import numpy as np

W, H = 0.5, 0.7            # m
MASS = 0.3                 # kg
Z0 = 1.5                   # m, the flat cloth's height
MEMBRANE_STIFFNESS = 500.0  # N/m, Young's modulus x thickness
GRAVITY = 9.81             # m/s^2
DAMPING = 2.0              # 1/s, mass-proportional
V_REST = 1e-2              # m/s
REST_CHECKS = 5
CHECK_S = 0.02             # s
T_MAX = float(os.environ.get("TMAX", "20.0"))  # s


def vertices(nx, ny):
    """Grid vertices, row by row (index j * nx + i), flat at Z0."""
    x, y = np.meshgrid(np.linspace(0.0, W, nx), np.linspace(0.0, H, ny), indexing="xy")
    return np.column_stack([x.ravel(), y.ravel(), np.full(x.size, Z0)])


def grid_edges(nx, ny):
    """The structural edges: each vertex to its right and upper neighbour."""
    index = np.arange(nx * ny).reshape(ny, nx)
    along_x = np.column_stack([index[:, :-1].ravel(), index[:, 1:].ravel()])
    along_y = np.column_stack([index[:-1, :].ravel(), index[1:, :].ravel()])
    return np.vstack([along_x, along_y])


def grid_triangles(nx, ny):
    """Two triangles per grid cell."""
    index = np.arange(nx * ny).reshape(ny, nx)
    a, b = index[:-1, :-1].ravel(), index[:-1, 1:].ravel()
    c, d = index[1:, :-1].ravel(), index[1:, 1:].ravel()
    return np.vstack([np.column_stack([a, b, d]), np.column_stack([a, d, c])])


def write_obj(path, nx, ny):
    """The flat grid as a Wavefront OBJ (1-based faces); returns its vertices."""
    points = vertices(nx, ny)
    with open(path, "w") as f:
        f.writelines(f"v {p[0]:.6f} {p[1]:.6f} {p[2]:.6f}\n" for p in points)
        f.writelines(f"f {t[0] + 1} {t[1] + 1} {t[2] + 1}\n" for t in grid_triangles(nx, ny))
    return points


def result(peer, nx, ny, wall_s, sim_s, steps, settled, points, rest, edges, **extra):
    """Prints and returns the run's one result line: timings, strain |l/l0 - 1| over the
    structural edges (mean, 99th percentile, max) and the vertical extent."""
    length = np.linalg.norm(points[edges[:, 0]] - points[edges[:, 1]], axis=1)
    rest_length = np.linalg.norm(rest[edges[:, 0]] - rest[edges[:, 1]], axis=1)
    strain = np.abs(length / rest_length - 1.0)
    line = dict(
        peer=peer, nx=nx, ny=ny, vertices=nx * ny, wall_s=wall_s, sim_s=sim_s, steps=steps,
        settled=bool(settled),
        strain_mean=float(strain.mean()), strain_p99=float(np.percentile(strain, 99)),
        strain_max=float(strain.max()),
        z_extent=float(points[:, 2].max() - points[:, 2].min()), **extra,
    )
    print(json.dumps(line), flush=True)
    return line


class RestWatch:
    """Counts consecutive checks with every vertex slower than V_REST."""

    def __init__(self):
        self.calm = 0

    def at_rest(self, max_speed):
        if not np.isfinite(max_speed):
            raise SystemExit("the simulation diverged")
        self.calm = self.calm + 1 if max_speed < V_REST else 0
        return self.calm >= REST_CHECKS
