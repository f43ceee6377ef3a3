//! The static hanging solve of the spring model.

use drape_garment::{GarmentModel, GarmentSpec, Material, NodeId, Style};
use drape_geom::{Point3, Vector3};
use drape_physics::spring_model::{HangParams, Hold, hang, hang_between};

fn pullover(material: Material) -> GarmentModel {
    let mut spec = GarmentSpec::with_defaults(Style::Pullover);
    spec.material = material;
    GarmentModel::build(&spec).unwrap()
}

#[test]
fn every_hold_reaches_equilibrium_hanging_free_below_the_grip() {
    for material in [Material::stiff(), Material::soft()] {
        let model = pullover(material);
        for node in 0..model.nodes.len() {
            let shape = hang(&model, &Hold::node(node), &HangParams::default()).unwrap();
            let d = shape.diagnostics;
            assert!(
                d.converged && d.residual_relative < 1e-6,
                "node {}: {d:?}",
                node + 1
            );
            // +Z of the grip points down: every node is below the held one.
            let held = shape.nodes_in_grip[node];
            assert!(
                held.coords.norm() < 1e-4,
                "held node {} off the grip: {held}",
                node + 1
            );
            for (j, p) in shape.nodes_in_grip.iter().enumerate() {
                assert!(
                    p.z >= held.z - 1e-6,
                    "node {} is {} m above the held node {}",
                    j + 1,
                    held.z - p.z,
                    node + 1
                );
                let z_world = (shape.world_from_grip * p).z;
                assert!(z_world > 0.01, "node {} still on the table", j + 1);
            }
        }
    }
}

#[test]
fn mirror_nodes_give_mirror_image_states() {
    let model = pullover(Material::stiff());
    let params = HangParams::default();
    for node in 0..model.nodes.len() {
        let mirror = model.mirror[node].index();
        if mirror <= node {
            continue;
        }
        let a = hang(&model, &Hold::node(node), &params).unwrap();
        let b = hang(&model, &Hold::node(mirror), &params).unwrap();
        let worst = (0..model.nodes.len())
            .map(|j| {
                let p = a.nodes_in_grip[j];
                let q = b.nodes_in_grip[model.mirror[j].index()];
                (p.x + q.x)
                    .abs()
                    .max((p.y - q.y).abs())
                    .max((p.z - q.z).abs())
            })
            .fold(0.0, f64::max);
        eprintln!("{} {}", node + 1, worst);
        assert!(
            worst < 1e-3,
            "state {} vs {}: {worst} m",
            NodeId::from_index(node),
            NodeId::from_index(mirror)
        );
    }
}

#[test]
fn a_towel_too_stiff_to_bend_hangs_flat_in_the_grip_plane() {
    // Without bending the compression springs buckle every which way and
    // the towel held at a corner crumples out of its plane (by ~5 cm);
    // bending hinges far stiffer than any fabric keep it a plane sheet.
    let model = GarmentModel::build(&GarmentSpec::with_defaults(Style::Towel)).unwrap();
    let out_of_plane = |bending_scale: f64| {
        let params = HangParams {
            bending_scale,
            ..HangParams::default()
        };
        let shape = hang(&model, &Hold::node(0), &params).unwrap();
        assert!(shape.diagnostics.converged, "{:?}", shape.diagnostics);
        // +Y of the grip frame is the cloth normal at the grip.
        shape
            .nodes_in_grip
            .iter()
            .map(|p| p.y.abs())
            .fold(0.0, f64::max)
    };
    assert!(out_of_plane(1e4) < 1e-3);
    assert!(out_of_plane(0.0) > 1e-2);
}

/// The hanging shape of `node` in its simulation's world.
fn hanging_in_world(model: &GarmentModel, node: usize) -> Vec<Point3> {
    let shape = hang(model, &Hold::node(node), &HangParams::default()).unwrap();
    shape
        .nodes_in_grip
        .iter()
        .map(|p| shape.world_from_grip * p)
        .collect()
}

#[test]
fn a_second_hold_where_the_cloth_already_hangs_changes_nothing() {
    // The garment at rest from the hem corner, then also held where its
    // shoulder hangs: that point feels no pull, so the shape stays, but for
    // the few millimetres the one-hold solve's grip-plane term had held it
    // (two holds fix the turn about the vertical without it).
    let model = pullover(Material::stiff());
    let (hem, shoulder) = (
        model.part("left_hem_corner").unwrap(),
        model.part("left_shoulder").unwrap(),
    );
    let start = hanging_in_world(&model, hem.index());
    let (after, diagnostics) = hang_between(
        &model,
        &start,
        &Hold::node(hem.index()),
        &Hold::node(shoulder.index()),
        start[shoulder.index()],
        &HangParams::default(),
    )
    .unwrap();
    assert!(diagnostics.converged, "{diagnostics:?}");
    for (k, (a, b)) in after.iter().zip(&start).enumerate() {
        assert!(
            (a - b).norm() < 1e-2,
            "node {} moved {} m",
            k + 1,
            (a - b).norm()
        );
    }
}

#[test]
fn held_at_both_shoulders_the_garment_hangs_between_them_mirror_symmetric() {
    let model = pullover(Material::stiff());
    let left = model.part("left_shoulder").unwrap().index();
    let right = model.part("right_shoulder").unwrap().index();
    let start = hanging_in_world(&model, left);
    // The right shoulder drawn to where the garment, spread, puts it: the
    // flat shoulder-to-shoulder distance along world X from the left one.
    let span = (model.nodes[left] - model.nodes[right]).norm();
    let target = start[left] + Vector3::x() * span;
    let (x, diagnostics) = hang_between(
        &model,
        &start,
        &Hold::node(left),
        &Hold::node(right),
        target,
        &HangParams::default(),
    )
    .unwrap();
    assert!(diagnostics.converged, "{diagnostics:?}");
    assert!((x[left] - start[left]).norm() < 1e-4);
    assert!((x[right] - target).norm() < 1e-4);
    // Everything hangs below the grips, and mirror nodes lie mirrored about
    // the plane halfway between the shoulders, at the same height.
    let middle = 0.5 * (start[left].x + target.x);
    for k in 0..model.nodes.len() {
        assert!(
            x[k].z <= start[left].z + 1e-4,
            "node {} above the grips",
            k + 1
        );
        let m = model.mirror[k].index();
        let (p, q) = (x[k], x[m]);
        assert!(
            ((p.x - middle) + (q.x - middle)).abs() < 2e-3 && (p.z - q.z).abs() < 2e-3,
            "node {} at {p}, its mirror {} at {q}",
            k + 1,
            m + 1
        );
    }
}
