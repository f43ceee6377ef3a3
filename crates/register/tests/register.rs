//! The registration on shapes whose answer is known: a look rendered from a
//! constructed shape of the pullover model (its exact depth, no noise), and
//! the registration started from another shape.

use drape_camera::{StereoRig, StereoRigSpec};
use drape_garment::{GarmentModel, GarmentSpec, Style};
use drape_geom::{Point2, Point3, Pose, Real, Vector3};
use drape_imaging::Mask;
use drape_register::{Anchor, RegisterParams, Registration, Visibility, register};
use drape_robot::{DepthImage, Observation};
use image::RgbImage;

fn model() -> GarmentModel {
    GarmentModel::build(&GarmentSpec::with_defaults(Style::Pullover)).unwrap()
}

fn rig() -> StereoRig {
    StereoRig::looking_at(
        &StereoRigSpec::default(),
        &Point3::new(0.0, -1.6, 1.1),
        &Point3::new(0.0, 0.0, 1.1),
        &Vector3::z(),
    )
    .unwrap()
}

/// The flat layout stood up in the plane `y = 0`, facing the cameras (at
/// −y), its top at 1.5 m; then `bend` moves each point.
fn standing(model: &GarmentModel, bend: impl Fn(&Point3) -> Point3) -> Vec<Point3> {
    let top = model.nodes.iter().map(|p| p.y).fold(Real::MIN, Real::max);
    model
        .nodes
        .iter()
        .map(|p| bend(&Point3::new(p.x, 0.0, 1.5 - (top - p.y))))
        .collect()
}

/// A look at `shape`: each camera's exact depth of the model's triangles,
/// and the region they cover.
fn look_at(model: &GarmentModel, shape: &[Point3]) -> (Observation, [Mask; 2]) {
    let rig = rig();
    let (w, h) = rig.left().image_size();
    let cameras = [rig.left(), rig.right()];
    let mut regions = Vec::new();
    let mut depths = Vec::new();
    for camera in cameras {
        let pixels: Vec<Point2> = shape.iter().map(|p| camera.project(p).unwrap()).collect();
        let z: Vec<Real> = shape
            .iter()
            .map(|p| (camera.camera_from_world() * p).z)
            .collect();
        let raster =
            drape_imaging::rasterize(w as usize, h as usize, &pixels, &z, &model.triangles);
        let depth = DepthImage::from_fn(w, h, |u, v| {
            image::Luma([raster
                .depth_at(u as usize, v as usize)
                .map_or(f32::NAN, |d| d as f32)])
        });
        regions.push(Mask::from_fn(w as usize, h as usize, |u, v| {
            raster.depth_at(u, v).is_some()
        }));
        depths.push(depth);
    }
    let images = [RgbImage::new(w, h), RgbImage::new(w, h)];
    let look = Observation::new(images, rig, Pose::identity())
        .and_then(|look| look.with_depth([Some(depths[0].clone()), Some(depths[1].clone())]))
        .unwrap();
    (look, [regions[0].clone(), regions[1].clone()])
}

fn held_at(model: &GarmentModel, shape: &[Point3], node: usize) -> Vec<Anchor> {
    let _ = model;
    vec![Anchor {
        weights: vec![(node, 1.0)],
        at: shape[node],
    }]
}

/// `start` registered onto `look` and its `regions` with the default
/// parameters, held at its first node where `start` has it.
fn register_held_at_node_1(
    look: &Observation,
    regions: &[Mask; 2],
    model: &GarmentModel,
    start: &[Point3],
) -> Registration {
    register(
        look,
        [&regions[0], &regions[1]],
        model,
        start,
        &held_at(model, start, 0),
        &RegisterParams::default(),
    )
    .unwrap()
}

/// The standing garment rolled round a vertical cylinder of 1.5 m radius
/// (its sleeves' ends 16 cm nearer the cameras than its middle line), then
/// swung 6° about the shoulder it hangs from, in the cameras' view: every
/// length of the flat garment kept, as cloth keeps it.
fn bent_and_swung(model: &GarmentModel) -> Vec<Point3> {
    let radius = 1.5;
    let bent = standing(model, |p| {
        let a = p.x / radius;
        Point3::new(radius * a.sin(), -radius * (1.0 - a.cos()), p.z)
    });
    let pivot = bent[0];
    let (s, c) = 6f64.to_radians().sin_cos();
    bent.iter()
        .map(|p| {
            let d = p - pivot;
            pivot + Vector3::new(c * d.x - s * d.z, d.y, s * d.x + c * d.z)
        })
        .collect()
}

fn worst_node_error(a: &[Point3], b: &[Point3]) -> Real {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p - q).norm())
        .fold(0.0, Real::max)
}

#[test]
fn a_bent_and_swung_shape_is_registered_back_from_noiseless_depth_within_a_centimetre_a_node() {
    let model = model();
    let truth = bent_and_swung(&model);
    let (look, regions) = look_at(&model, &truth);
    let start = standing(&model, |p| *p);
    let held = 0; // node 1, a shoulder
    let anchors = held_at(&model, &truth, held);
    let before = worst_node_error(
        &start.iter().map(|p| p.coords.into()).collect::<Vec<_>>(),
        &truth,
    );
    assert!(before > 0.07, "the start is {before} m off at worst");
    let fit = register(
        &look,
        [&regions[0], &regions[1]],
        &model,
        &start,
        &anchors,
        &RegisterParams::default(),
    )
    .unwrap();
    let worst = worst_node_error(&fit.nodes, &truth);
    assert!(
        worst < 0.01,
        "registered {worst} m off at worst: {:?}",
        fit.views
    );
    assert!(fit.used_depth);
    for view in &fit.views {
        assert!(view.depth_rms_m.unwrap() < 0.005, "{view:?}");
    }
    // A flat sheet facing the cameras: every node is seen by both.
    assert!(
        (0..truth.len()).all(|i| fit.seen_by_both(i)),
        "{:?}",
        fit.visibility
    );
}

#[test]
fn a_node_behind_a_fold_is_hidden_and_one_outside_the_image_out_of_view() {
    let model = model();
    // Everything below the armpits' row (nodes 4 to 6) folded up about it,
    // 6 cm nearer the cameras: a flap over the shoulders and the neck.
    let crease = 1.5 - (0.66 - 0.44);
    let truth = standing(&model, |p| match p.z < crease - 1e-9 {
        true => Point3::new(p.x, -0.06, 2.0 * crease - p.z),
        false => *p,
    });
    let top = truth.iter().map(|p| p.z).fold(Real::MIN, Real::max);
    let (look, regions) = look_at(&model, &truth);
    let fit = register_held_at_node_1(&look, &regions, &model, &truth);
    // The nodes of the upper part behind the flap, clear of its edges.
    let behind: Vec<usize> = (0..truth.len())
        .filter(|&i| {
            let p = truth[i];
            p.y > -0.01 && p.x.abs() < 0.2 && p.z > crease + 0.03 && p.z < top - 0.03
        })
        .collect();
    assert!(!behind.is_empty(), "the fold hides no node of this model");
    for &i in &behind {
        assert_eq!(
            fit.visibility[i],
            [Visibility::Hidden; 2],
            "node {} at {:?}, registered at {:?}",
            i + 1,
            truth[i],
            fit.nodes[i]
        );
    }
    // The hem, folded up to the flap's top edge, faces the cameras.
    for i in 9..12 {
        assert_eq!(fit.visibility[i][0], Visibility::Seen, "node {}", i + 1);
    }

    // Turned away, the garment is out of both views.
    let away: Vec<Point3> = truth
        .iter()
        .map(|p| p + Vector3::new(5.0, 0.0, 0.0))
        .collect();
    let fit = register_held_at_node_1(&look, &regions, &model, &away);
    assert!(
        fit.visibility
            .iter()
            .all(|v| *v == [Visibility::OutOfView; 2])
    );
}

#[test]
fn a_shape_of_another_model_is_refused() {
    let model = model();
    let truth = standing(&model, |p| *p);
    let (look, regions) = look_at(&model, &truth);
    let error = register(
        &look,
        [&regions[0], &regions[1]],
        &model,
        &truth[..5],
        &[],
        &RegisterParams::default(),
    )
    .unwrap_err();
    assert_eq!(
        error.to_string(),
        format!("the shape has 5 nodes, the garment model {}", truth.len())
    );
}
