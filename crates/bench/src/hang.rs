//! Protocol `hang`: the world's cloth physics against peer simulators.
//!
//! The task is `peers/task.py`'s: a 0.5 × 0.7 m rectangle of
//! 0.3 kg on an `nx × ny` vertex grid, membrane stiffness 500 N/m
//! (Young's modulus × thickness, Poisson 0.3, as MuJoCo's `elasticity`
//! element is given), bending stiffness that of MuJoCo's 1 mm plate
//! (`E t³ / 12(1 − ν²)`), lying flat at z = 1.5 m with vertex 0 pinned,
//! gravity, damping 2/s, run until every vertex is slower than 1 cm/s, the
//! criterion the peers stop on; our `wall_s`, strain and extent are taken
//! there. We also settle to equilibrium (every vertex's static force
//! residual below 2 % of its weight as well, our world's criterion) and
//! report that time as `equilibrium_wall_s`: slow is not yet at rest.
//! Strain `|l/l0 − 1|` over the structural grid edges (mean and 99th
//! percentile, numpy's linear interpolation), and the vertical extent.
//!
//! Our figures are the median wall time of three runs on one thread. The
//! peers run in the same benchmark when `python3 -c "import mujoco,
//! pybullet"` works (the project's own scripts in `peers/`, or the folder
//! `DRAPE_PEERS_DIR` names); otherwise the figures in `peers/README.md` are
//! quoted with `measured_here: false`.

use std::path::{Path, PathBuf};
use std::process::Command;

use drape_geom::{Point3, Pose, Real};
use drape_physics::cloth::{
    Cloth, ClothMaterial, ClothSim, RelaxParams, SettleReport, Surroundings, grid_mesh,
};
use serde::Serialize;
use serde_json::Value;

use crate::{BenchError, Outcome};

/// Width, height (m), total mass (kg) and initial height (m) of the task.
const WIDTH_M: Real = 0.5;
const HEIGHT_M: Real = 0.7;
const MASS_KG: Real = 0.3;
const Z0_M: Real = 1.5;
/// Membrane stiffness `E t`, N/m, Poisson's ratio and thickness of the peers.
const MEMBRANE_N_M: Real = 500.0;
const POISSON: Real = 0.3;
const THICKNESS_M: Real = 1e-3;

/// One row of the `hang` table (the `bench.json` keys of BENCHMARKS.md, and
/// our diagnostics beside them).
#[derive(Clone, Debug, Serialize)]
pub struct HangResult {
    /// `[nx, ny]`.
    pub grid: [usize; 2],
    /// `drape`, `mujoco` or `pybullet`.
    pub engine: String,
    /// Whether this figure was measured in this run.
    pub measured_here: bool,
    /// Wall time to settle, s.
    pub wall_s: Real,
    /// Whether the run met its settle criterion.
    pub settled: bool,
    /// Mean structural-edge strain.
    pub strain_mean: Real,
    /// 99th percentile structural-edge strain.
    pub strain_p99: Real,
    /// Vertical extent of the hanging cloth, m.
    pub z_extent_m: Real,
    /// Anything else the engine reported (steps, residual, ...).
    #[serde(skip_serializing_if = "Value::is_null")]
    pub details: Value,
}

/// The task's cloth on an `nx × ny` grid, lying flat at z = 1.5 m.
pub fn task_cloth(nx: usize, ny: usize) -> Result<(Cloth, Vec<Point3>), String> {
    let (uv, triangles) =
        grid_mesh(nx, ny, WIDTH_M, HEIGHT_M).ok_or("grid must be at least 2 × 2")?;
    let material = ClothMaterial {
        areal_density_kg_m2: MASS_KG / (WIDTH_M * HEIGHT_M),
        stretch_n_m: MEMBRANE_N_M,
        poisson: POISSON,
        shear_n_m: MEMBRANE_N_M / (2.0 * (1.0 + POISSON)),
        bending_n_m: MEMBRANE_N_M * THICKNESS_M * THICKNESS_M / (12.0 * (1.0 - POISSON * POISSON)),
    };
    let cloth = Cloth::new(uv, triangles, material).map_err(|e| e.to_string())?;
    let x0 = cloth.flat_positions(&Pose::translation(0.0, 0.0, Z0_M));
    Ok((cloth, x0))
}

/// Strains `|l/l0 − 1|` of the structural (grid-aligned) edges.
pub fn structural_strains(nx: usize, ny: usize, x: &[Point3], x0: &[Point3]) -> Vec<Real> {
    let mut s = Vec::with_capacity(2 * nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            let k = j * nx + i;
            let mut push = |a: usize, b: usize| {
                s.push(((x[a] - x[b]).norm() / (x0[a] - x0[b]).norm() - 1.0).abs());
            };
            if i + 1 < nx {
                push(k, k + 1);
            }
            if j + 1 < ny {
                push(k, k + nx);
            }
        }
    }
    s
}

/// Percentile `q` (0–100) with linear interpolation between order
/// statistics (numpy's default).
pub fn percentile(values: &[Real], q: Real) -> Real {
    let mut v = values.to_vec();
    v.sort_by(Real::total_cmp);
    let rank = q / 100.0 * (v.len() - 1) as Real;
    let (lo, hi) = (rank.floor() as usize, rank.ceil() as usize);
    v[lo] + (v[hi] - v[lo]) * (rank - lo as Real)
}

/// How a settle of the task stops.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Criterion {
    /// Every vertex slower than 1 cm/s: the task's (and the peers') criterion.
    Slow,
    /// Slow, and every static force residual below 2 % of a vertex weight.
    Equilibrium,
}

/// Settles the task on one grid; returns the final positions, rest
/// positions and the settle report.
pub fn settle_task(
    nx: usize,
    ny: usize,
    criterion: Criterion,
) -> Result<(Vec<Point3>, Vec<Point3>, SettleReport), String> {
    let (cloth, x0) = task_cloth(nx, ny)?;
    let mut sim =
        ClothSim::new(cloth, x0.clone(), Surroundings::default()).map_err(|e| e.to_string())?;
    sim.pin(0, x0[0]);
    let params = match criterion {
        Criterion::Slow => RelaxParams {
            residual_tol: Real::INFINITY,
            ..RelaxParams::default()
        },
        Criterion::Equilibrium => RelaxParams::default(),
    };
    let report = sim.settle(&params).map_err(|e| e.to_string())?;
    Ok((sim.x, x0, report))
}

fn drape_row(nx: usize, ny: usize, runs: usize) -> Result<HangResult, BenchError> {
    let stage = |reason: String| BenchError::Stage {
        stage: format!("hang {nx}x{ny}"),
        reason,
    };
    let mut results = Vec::new();
    for _ in 0..runs {
        results.push(settle_task(nx, ny, Criterion::Slow).map_err(stage)?);
    }
    let mut walls: Vec<Real> = results.iter().map(|r| r.2.wall_s).collect();
    walls.sort_by(Real::total_cmp);
    let mut at_rest = Vec::new();
    for _ in 0..runs {
        at_rest.push(settle_task(nx, ny, Criterion::Equilibrium).map_err(stage)?);
    }
    let mut rest_walls: Vec<Real> = at_rest.iter().map(|r| r.2.wall_s).collect();
    rest_walls.sort_by(Real::total_cmp);
    let (rest_x, _, rest_report) = &at_rest[0];
    let rest_bottom = rest_x.iter().map(|p| p.z).fold(Real::MAX, Real::min);
    let (x, x0, report) = &results[0];
    let strains = structural_strains(nx, ny, x, x0);
    let top = x.iter().map(|p| p.z).fold(Real::MIN, Real::max);
    let bottom = x.iter().map(|p| p.z).fold(Real::MAX, Real::min);
    Ok(HangResult {
        grid: [nx, ny],
        engine: "drape".into(),
        measured_here: true,
        wall_s: walls[walls.len() / 2],
        settled: report.settled,
        strain_mean: strains.iter().sum::<Real>() / strains.len() as Real,
        strain_p99: percentile(&strains, 99.0),
        z_extent_m: top - bottom,
        details: serde_json::json!({
            "runs": runs,
            "wall_min_s": walls[0],
            "wall_max_s": walls[walls.len() - 1],
            "steps": report.steps,
            "factorizations": report.factorizations,
            "simulated_s": report.simulated_s,
            "max_speed_m_s": report.max_speed_m_s,
            "max_residual_over_vertex_weight": report.max_residual,
            "strain_max": strains.iter().copied().fold(0.0, Real::max),
            "vertices": nx * ny,
            "equilibrium_wall_s": rest_walls[rest_walls.len() / 2],
            "equilibrium_settled": rest_report.settled,
            "equilibrium_steps": rest_report.steps,
            "equilibrium_strain_p99": percentile(&structural_strains(nx, ny, rest_x, x0), 99.0),
            "equilibrium_z_extent_m": rest_x.iter().map(|p| p.z).fold(Real::MIN, Real::max) - rest_bottom,
        }),
    })
}

fn peers_dir() -> PathBuf {
    std::env::var_os("DRAPE_PEERS_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("peers"))
}

fn peers_available(dir: &Path) -> bool {
    dir.join("mujoco_hang.py").exists()
        && Command::new("python3")
            .args(["-c", "import mujoco, pybullet"])
            .output()
            .is_ok_and(|o| o.status.success())
}

/// Runs one peer script and parses its result line (a JSON object).
fn run_peer(dir: &Path, engine: &str, script: &str, args: &[&str], grid: [usize; 2]) -> HangResult {
    let output = Command::new("python3")
        .arg(dir.join(script))
        .args(args)
        .output();
    let parsed = output.ok().and_then(|o| {
        String::from_utf8_lossy(&o.stdout)
            .lines()
            .rev()
            .find(|l| l.starts_with('{'))
            .and_then(|l| serde_json::from_str::<Value>(l).ok())
    });
    match parsed {
        Some(v) => {
            let num = |k: &str| v.get(k).and_then(Value::as_f64).unwrap_or(Real::NAN);
            HangResult {
                grid,
                engine: engine.into(),
                measured_here: true,
                wall_s: num("wall_s"),
                settled: v.get("settled").and_then(Value::as_bool).unwrap_or(false),
                strain_mean: num("strain_mean"),
                strain_p99: num("strain_p99"),
                z_extent_m: num("z_extent"),
                details: v,
            }
        }
        None => HangResult {
            grid,
            engine: engine.into(),
            measured_here: false,
            wall_s: Real::NAN,
            settled: false,
            strain_mean: Real::NAN,
            strain_p99: Real::NAN,
            z_extent_m: Real::NAN,
            details: serde_json::json!({"error": format!("{script} failed or printed no result")}),
        },
    }
}

/// The figures of `peers/README.md` (a 2-core machine like ours), for when they
/// cannot run here.
fn quoted_peers() -> Vec<HangResult> {
    let row =
        |grid: [usize; 2], engine: &str, wall_s, strain_mean, strain_p99, z_extent_m| HangResult {
            grid,
            engine: String::from(engine),
            measured_here: false,
            wall_s,
            settled: true,
            strain_mean,
            strain_p99,
            z_extent_m,
            details: serde_json::json!({"source": "crates/bench/peers/README.md"}),
        };
    vec![
        row([21, 29], "mujoco", 4.8, 0.0038, 0.034, 0.874),
        row([41, 57], "mujoco", 42.0, 0.0037, 0.033, 0.877),
        row([21, 29], "pybullet", 10.0, Real::NAN, Real::NAN, Real::NAN),
    ]
}

/// Runs the protocol.
pub fn run(_out: &Path) -> Result<Outcome, BenchError> {
    let grids = [[21, 29], [41, 57]];
    let mut rows = Vec::new();
    for [nx, ny] in grids {
        rows.push(drape_row(nx, ny, 3)?);
    }
    let dir = peers_dir();
    let peers_here = peers_available(&dir);
    if peers_here {
        for [nx, ny] in grids {
            let (sx, sy) = (nx.to_string(), ny.to_string());
            rows.push(run_peer(
                &dir,
                "mujoco",
                "mujoco_hang.py",
                &[&sx, &sy, "fem", "0.005"],
                [nx, ny],
            ));
        }
        rows.push(run_peer(
            &dir,
            "pybullet",
            "pybullet_hang.py",
            &["21", "29", "0.0005"],
            [21, 29],
        ));
    } else {
        rows.extend(quoted_peers());
    }
    let mut table = String::from(
        "| grid | engine | measured here | wall (s) | settled | strain mean | strain p99 | vertical extent (m) |\n|---|---|---|---|---|---|---|---|\n",
    );
    for r in &rows {
        table.push_str(&format!(
            "| {}×{} | {} | {} | {:.3} | {} | {:.2} % | {:.2} % | {:.3} |\n",
            r.grid[0],
            r.grid[1],
            r.engine,
            r.measured_here,
            r.wall_s,
            r.settled,
            100.0 * r.strain_mean,
            100.0 * r.strain_p99,
            r.z_extent_m
        ));
        if r.engine == "drape" {
            let d = &r.details;
            table.push_str(&format!(
                "| {}×{} | drape, to rest | true | {:.3} | {} | | {:.2} % | {:.3} |\n",
                r.grid[0],
                r.grid[1],
                d["equilibrium_wall_s"].as_f64().unwrap_or(Real::NAN),
                d["equilibrium_settled"],
                100.0 * d["equilibrium_strain_p99"].as_f64().unwrap_or(Real::NAN),
                d["equilibrium_z_extent_m"].as_f64().unwrap_or(Real::NAN)
            ));
        }
    }
    let ours = |g: [usize; 2]| rows.iter().find(|r| r.engine == "drape" && r.grid == g);
    let theirs = |g: [usize; 2]| rows.iter().find(|r| r.engine == "mujoco" && r.grid == g);
    let mut summary = String::from("hang:");
    for g in grids {
        if let (Some(a), Some(b)) = (ours(g), theirs(g)) {
            summary.push_str(&format!(
                " {}x{} drape {:.2} s vs mujoco {:.1} s (p99 strain {:.2} % vs {:.2} %, extent {:.3} vs {:.3} m);",
                g[0],
                g[1],
                a.wall_s,
                b.wall_s,
                100.0 * a.strain_p99,
                100.0 * b.strain_p99,
                a.z_extent_m,
                b.z_extent_m
            ));
        }
    }
    let note = if peers_here {
        "Peers measured in this run, on this machine.\n"
    } else {
        "Peers could not run here (python3 with mujoco and pybullet); their figures are quoted from crates/bench/peers/README.md (measured_here: false).\n"
    };
    Ok(Outcome {
        figures: serde_json::to_value(&rows).map_err(|e| BenchError::Stage {
            stage: "hang".into(),
            reason: e.to_string(),
        })?,
        report_md: format!(
            "Task: crates/bench/peers/task.py (0.5 × 0.7 m, 0.3 kg, 500 N/m, corner pinned, damping 2/s, settle below 1 cm/s, where every engine's figures are taken). drape times are medians of 3 runs on one thread; `details.equilibrium_wall_s` in bench.json is drape's time to rest (also a force residual below 2 % of a vertex weight).\n\n{table}\n{note}"
        ),
        summary: summary.trim_end_matches(';').to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentile_matches_numpy() {
        // numpy.percentile([1, 2, 3, 4], 99) = 3.97
        assert!((percentile(&[4.0, 1.0, 3.0, 2.0], 99.0) - 3.97).abs() < 1e-12);
    }

    /// The peers run the task `peers/task.py` defines: the same one as ours.
    #[test]
    fn peer_task_is_ours() {
        let script = std::fs::read_to_string(peers_dir().join("task.py")).unwrap();
        let value = |name: &str| -> Real {
            let line = script
                .lines()
                .find(|l| l.starts_with(&format!("{name} ")))
                .unwrap_or_else(|| panic!("{name} in task.py"));
            let expr = line.split('=').nth(1).unwrap().split('#').next().unwrap();
            expr.trim().parse().unwrap()
        };
        assert_eq!(value("MASS"), MASS_KG);
        assert_eq!(value("Z0"), Z0_M);
        assert_eq!(value("MEMBRANE_STIFFNESS"), MEMBRANE_N_M);
        assert!(script.contains(&format!("W, H = {WIDTH_M}, {HEIGHT_M}")));
    }

    #[test]
    fn task_has_the_peers_mass_and_size() {
        let (cloth, x0) = task_cloth(5, 7).unwrap();
        assert!((cloth.total_mass_kg() - MASS_KG).abs() < 1e-12);
        assert!((x0[34].x - WIDTH_M).abs() < 1e-12 && (x0[34].y - HEIGHT_M).abs() < 1e-12);
    }
}
