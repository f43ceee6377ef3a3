//! The stereo edge depth on constructed scenes of known depth.

use drape_camera::{Camera, Distortion, StereoRig};
use drape_estimate::Appearance;
use drape_estimate::edge_depth::{ObservedEdges, RowEdges, edge_depth_error, observed_edges};
use drape_geom::{Point2, Real};
use drape_imaging::Mask;

/// A rectangle in the left camera's frame: `x` in `x0..x1`, `y` in `y0..y1`,
/// on the plane `z = z0 + slope·x`.
struct Patch {
    x: (Real, Real),
    y: (Real, Real),
    z0: Real,
    slope: Real,
}

impl Patch {
    /// Facing the left camera, 60 cm tall, at depth `z0`.
    fn upright(x: (Real, Real), z0: Real) -> Patch {
        Patch {
            x,
            y: (-0.3, 0.3),
            z0,
            slope: 0.0,
        }
    }

    /// The pixels of `camera` whose ray meets the patch.
    fn mask(&self, camera: &Camera, left: &Camera) -> Mask {
        let (w, h) = camera.image_size();
        let left_from_world = left.camera_from_world();
        Mask::from_fn(w as usize, h as usize, |u, v| {
            let ray = camera
                .ray(&Point2::new(u as Real, v as Real))
                .expect("an undistorted rig");
            let o = left_from_world * ray.origin;
            let d = left_from_world.rotation * ray.direction.vector();
            // o + s d on z = z0 + slope x.
            let s = (self.z0 + self.slope * o.x - o.z) / (d.z - self.slope * d.x);
            let p = o + d * s;
            s > 0.0 && (self.x.0..self.x.1).contains(&p.x) && (self.y.0..self.y.1).contains(&p.y)
        })
    }

    /// The patch's masks in both views of `rig`.
    fn masks(&self, rig: &StereoRig) -> [Mask; 2] {
        [rig.left(), rig.right()].map(|c| self.mask(c, rig.left()))
    }

    fn depth_at(&self, x: Real) -> Real {
        self.z0 + self.slope * x
    }
}

/// One pixel of disparity at depth `z`, in depth: the measurement's
/// resolution with masks of whole pixels.
fn one_pixel_of_disparity(rig: &StereoRig, z: Real) -> Real {
    z * z / (rig.left().intrinsics().fx * rig.baseline_m())
}

#[test]
fn the_edges_of_a_slanted_patch_are_found_at_their_depth() {
    let rig = StereoRig::default_cell(640, 480).unwrap();
    for (z0, slope) in [(1.5, 0.0), (2.0, 0.0), (1.8, 0.5), (1.8, -0.5)] {
        let patch = Patch {
            x: (-0.2, 0.15),
            y: (-0.3, 0.3),
            z0,
            slope,
        };
        let masks = patch.masks(&rig);
        let observed = observed_edges(&rig, [&masks[0], &masks[1]], z0);
        let rows: Vec<RowEdges> = observed.rows.iter().flatten().copied().collect();
        assert!(rows.len() > 100, "{z0} {slope}: {} rows", rows.len());
        for (edge, x) in [(0, patch.x.0), (1, patch.x.1)] {
            let expected = patch.depth_at(x);
            // Every row's but where the top and bottom, which perspective
            // slants on a slanted patch, meet the side at a grazing angle.
            let found: Vec<Real> = rows
                .iter()
                .filter_map(|r| [r.left_m, r.right_m][edge])
                .collect();
            let least = if slope == 0.0 {
                rows.len() - 2
            } else {
                rows.len() * 4 / 5
            };
            assert!(
                found.len() >= least,
                "{z0} {slope} edge {edge}: {}",
                found.len()
            );
            let mean = found.iter().sum::<Real>() / found.len() as Real;
            let bound = one_pixel_of_disparity(&rig, expected);
            assert!(
                (mean - expected).abs() < bound,
                "{z0} {slope} edge {edge}: {mean} for {expected} (±{bound})"
            );
        }
    }
}

#[test]
fn a_close_patch_is_found_through_distorted_lenses() {
    // Barrel distortion whose model folds back not far outside the image:
    // at a close grip the near end of the searched range lies beyond it.
    let cell = StereoRig::default_cell(640, 480).unwrap();
    let lens = Distortion {
        k1: -0.28,
        k2: 0.09,
        p1: 0.0,
        p2: 0.0,
        k3: -0.01,
    };
    let left = Camera::new(
        *cell.left().intrinsics(),
        lens,
        *cell.left().world_from_camera(),
    )
    .unwrap();
    let rig = StereoRig::new(
        left,
        *cell.right().intrinsics(),
        lens,
        cell.right_from_left(),
    )
    .unwrap();
    let patch = Patch {
        x: (-0.15, 0.1),
        y: (-0.2, 0.2),
        z0: 1.0,
        slope: 0.0,
    };
    let masks = patch.masks(&rig);
    let observed = observed_edges(&rig, [&masks[0], &masks[1]], 1.0);
    let rows = observed.rows.iter().flatten().count();
    // Every edge but where the bowed top and bottom run along the rows.
    let found: Vec<f64> = observed
        .rows
        .iter()
        .flatten()
        .flat_map(|r| [r.left_m, r.right_m])
        .flatten()
        .collect();
    assert!(
        found.len() as f64 > 0.8 * (2 * rows) as f64,
        "{} of {}",
        found.len(),
        2 * rows
    );
    let bound = one_pixel_of_disparity(&rig, 1.0);
    for z in found {
        assert!((z - 1.0).abs() < 2.0 * bound, "{z}");
    }
}

#[test]
fn a_region_cut_by_the_image_side_has_no_edge_there() {
    let rig = StereoRig::default_cell(640, 480).unwrap();
    // Wider than the left view at 1.5 m: cut on both sides in the left image.
    let patch = Patch::upright((-1.5, 1.5), 1.5);
    let masks = patch.masks(&rig);
    assert!(masks[0].get(0, 240) && masks[0].get(639, 240));
    let observed = observed_edges(&rig, [&masks[0], &masks[1]], 1.5);
    let rows: Vec<_> = observed.rows.iter().flatten().collect();
    assert!(!rows.is_empty());
    assert!(
        rows.iter()
            .all(|r| r.left_m.is_none() && r.right_m.is_none())
    );
}

#[test]
fn an_edge_cut_by_the_right_image_side_is_not_found() {
    let rig = StereoRig::default_cell(640, 480).unwrap();
    // In the left image the patch's left edge is a few pixels in; the right
    // camera, 12 cm to the right, sees it shifted past its left side.
    let patch = Patch::upright((-0.85, 0.0), 1.5);
    let masks = patch.masks(&rig);
    assert!(!masks[0].get(0, 240) && masks[0].get(30, 240) && masks[1].get(0, 240));
    let observed = observed_edges(&rig, [&masks[0], &masks[1]], 1.5);
    let rows: Vec<_> = observed.rows.iter().flatten().collect();
    assert!(!rows.is_empty());
    assert!(rows.iter().all(|r| r.left_m.is_none()));
    // The right edge is found but in the top and bottom rows, along which
    // the boundary runs.
    let found = rows.iter().filter(|r| r.right_m.is_some()).count();
    assert_eq!(found, rows.len() - 2);
}

#[test]
fn an_edge_outside_the_searched_range_is_not_found() {
    let rig = StereoRig::default_cell(640, 480).unwrap();
    let patch = Patch::upright((-0.2, 0.15), 1.5);
    let masks = patch.masks(&rig);
    // Searched around 4 m, a metre either way: the patch at 1.5 m is not in it.
    let observed = observed_edges(&rig, [&masks[0], &masks[1]], 4.0);
    assert!(observed.rows.iter().flatten().all(|r| r.left_m.is_none()));
    // A right view without the garment: no depth anywhere.
    let empty = Mask::new(640, 480);
    let observed = observed_edges(&rig, [&masks[0], &empty], 1.5);
    assert!(
        observed
            .rows
            .iter()
            .flatten()
            .all(|r| r.left_m.is_none() && r.right_m.is_none())
    );
}

/// One triangle, corners at depths 2.0 (top), 2.2 (bottom left) and 1.8
/// (bottom right).
fn triangle() -> (Appearance, Vec<[usize; 3]>) {
    let appearance = Appearance {
        nodes_px: vec![
            Point2::new(100.0, 10.0),
            Point2::new(50.0, 110.0),
            Point2::new(150.0, 110.0),
        ],
        depth_m: vec![2.0, 2.2, 1.8],
    };
    (appearance, vec![[0, 1, 2]])
}

#[test]
fn a_model_rows_edges_carry_the_depth_of_its_triangle_edges() {
    let (appearance, triangles) = triangle();
    let rows = appearance.row_edges(&triangles, 200);
    assert!(rows[9].is_none() && rows[111].is_none());
    // Row 60 is halfway down: inverse depth halfway between the ends', as
    // perspective interpolates it.
    let halfway = |a: Real, b: Real| 2.0 / (1.0 / a + 1.0 / b);
    let row = rows[60].unwrap();
    assert!((row.left_m.unwrap() - halfway(2.0, 2.2)).abs() < 1e-12);
    assert!((row.right_m.unwrap() - halfway(2.0, 1.8)).abs() < 1e-12);
    // Row 110, the bottom edge: its two ends.
    let row = rows[110].unwrap();
    assert!((row.left_m.unwrap() - 2.2).abs() < 1e-12);
    assert!((row.right_m.unwrap() - 1.8).abs() < 1e-12);
}

#[test]
fn the_edge_depth_error_is_the_mean_offset_capped_per_row() {
    let (appearance, triangles) = triangle();
    let own = ObservedEdges {
        rows: appearance.row_edges(&triangles, 200),
    };
    let offset = |d: Real| ObservedEdges {
        rows: own
            .rows
            .iter()
            .map(|r| {
                r.map(|r| RowEdges {
                    left_m: r.left_m.map(|z| z + d),
                    right_m: r.right_m.map(|z| z - d),
                })
            })
            .collect(),
    };
    let error = |observed: &ObservedEdges| edge_depth_error(observed, &appearance, &triangles);
    assert!(error(&own).unwrap().abs() < 1e-12);
    assert!((error(&offset(0.04)).unwrap() - 0.04).abs() < 1e-12);
    // A metre off counts as 15 cm, the cap.
    assert!((error(&offset(1.0)).unwrap() - 0.15).abs() < 1e-12);
    // Rows it does not share with the model do not count; a model that
    // shares too few edges with what was measured counts as the cap.
    let below = RowEdges {
        left_m: Some(2.0),
        right_m: Some(2.0),
    };
    let elsewhere = ObservedEdges {
        rows: (0..200).map(|v| (v > 105).then_some(below)).collect(),
    };
    assert_eq!(error(&elsewhere), Some(0.15));
    let some_rows = ObservedEdges {
        rows: (0..200).map(|v| (v > 80).then_some(below)).collect(),
    };
    assert!(error(&some_rows).unwrap() < 0.15);
    let nothing = ObservedEdges {
        rows: vec![None; 200],
    };
    assert_eq!(error(&nothing), None);
}
