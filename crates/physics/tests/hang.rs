//! The static hanging solve of the spring model.

use drape_garment::{GarmentModel, GarmentSpec, Material, NodeId, Style};
use drape_physics::spring_model::{HangParams, Hold, hang};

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
