//! Camera stages of `drape bench speed`: `triangulate_10k` (10,000 pixel
//! pairs through a distorted 640×480 rig: two undistortions, the linear
//! solution and the Levenberg-Marquardt refinement each) and `project_1m`
//! (1,000,000 world points through one distorted camera, into a reused
//! buffer).
//!
//! The rig is the simulated cell's default with a ZED2i's real factory
//! distortion (`tests/data/camera_vectors`), so that undistortion does real
//! work. Points are a deterministic low-discrepancy (Halton) set in the
//! hanging garment's volume, so every run times the same work.

use drape_camera::{Distortion, StereoRig, StereoRigSpec};
use drape_geom::{Point2, Point3, Real, Vector3};

use crate::{BenchError, Timing, time_runs};

/// The `i`-th element of the Halton sequence in `base`, in [0, 1).
fn halton(mut i: usize, base: usize) -> Real {
    let (mut f, mut r) = (1.0, 0.0);
    while i > 0 {
        f /= base as Real;
        r += f * (i % base) as Real;
        i /= base;
    }
    r
}

/// `n` points in a 1 m × 0.6 m × 1 m box around the default cell's target.
fn points(n: usize) -> Vec<Point3> {
    (1..=n)
        .map(|i| {
            let target = Point3::from(drape_camera::DEFAULT_CELL_TARGET);
            target
                + Vector3::new(
                    halton(i, 2) - 0.5,
                    0.6 * (halton(i, 3) - 0.5),
                    halton(i, 5) - 0.5,
                )
        })
        .collect()
}

fn rig() -> Result<StereoRig, BenchError> {
    let zed = Distortion {
        k1: -0.0542749,
        k2: 0.0268096,
        p1: 0.000204483,
        p2: -0.000310015,
        k3: -0.0104089,
    };
    let spec = StereoRigSpec {
        distortion: zed,
        ..Default::default()
    };
    StereoRig::looking_at(
        &spec,
        &Point3::from(drape_camera::DEFAULT_CELL_RIG_CENTRE),
        &Point3::from(drape_camera::DEFAULT_CELL_TARGET),
        &Vector3::z(),
    )
    .map_err(|e| BenchError::Stage {
        stage: "camera rig".into(),
        reason: e.to_string(),
    })
}

/// Times the camera stages, `runs` times each.
pub(crate) fn stages(runs: usize) -> Result<Vec<(String, Timing)>, BenchError> {
    let rig = rig()?;

    let pairs: Vec<(Point2, Point2)> = points(10_000)
        .iter()
        .filter_map(|p| Some((rig.left().project(p)?, rig.right().project(p)?)))
        .collect();
    if pairs.len() != 10_000 {
        return Err(BenchError::Stage {
            stage: "triangulate_10k".into(),
            reason: format!(
                "only {} of 10000 points project into both cameras",
                pairs.len()
            ),
        });
    }
    let triangulate = time_runs(runs, || {
        pairs
            .iter()
            .filter_map(|(l, r)| rig.triangulate(l, r))
            .count()
    });

    let world = points(1_000_000);
    let mut pixels = Vec::with_capacity(world.len());
    let project = time_runs(runs, || {
        rig.left().project_into(&world, &mut pixels);
        pixels.len()
    });
    Ok(vec![
        ("triangulate_10k".into(), triangulate),
        ("project_1m".into(), project),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_benchmark_points_are_seen_and_triangulated() {
        let rig = rig().unwrap();
        for p in points(200) {
            let (l, r) = (
                rig.left().project(&p).unwrap(),
                rig.right().project(&p).unwrap(),
            );
            assert!(rig.left().intrinsics().contains(&l) && rig.right().intrinsics().contains(&r));
            let t = rig.triangulate(&l, &r).unwrap();
            assert!((t.point_in_world - p).norm() < 1e-9);
        }
    }
}
