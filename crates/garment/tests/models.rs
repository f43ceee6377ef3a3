//! The garment models: sizes honoured, geometry consistent, bad sizes refused.

use approx::assert_relative_eq;
use drape_garment::{
    GarmentError, GarmentModel, GarmentSpec, Material, NodeId, Sizes, SpringKind, Style,
};
use drape_geom::{Point2, polygon_contains, polygon_signed_area};

fn build(style: Style, given: &[(&str, f64)]) -> Result<GarmentModel, GarmentError> {
    let given: Vec<(String, f64)> = given.iter().map(|(k, v)| (k.to_string(), *v)).collect();
    let sizes = Sizes::new(style, &given)?;
    GarmentModel::build(&GarmentSpec {
        style,
        sizes,
        material: Material::stiff(),
    })
}

fn node(model: &GarmentModel, n: u32) -> Point2 {
    model.nodes[NodeId(n).index()]
}

#[test]
fn pullover_rest_layout_has_the_sizes_asked_for() {
    let model = build(
        Style::Pullover,
        &[
            ("trunk_width_m", 0.47),
            ("trunk_length_m", 0.61),
            ("sleeve_length_m", 0.55),
            ("sleeve_width_m", 0.10),
            ("neck_width_m", 0.18),
        ],
    )
    .unwrap();
    assert_eq!(model.nodes.len(), 20);
    // The trunk's width at two rows of nodes, each sleeve's length and a
    // cuff's width.
    for (a, b, size_m) in [
        (1, 3, 0.47),
        (4, 6, 0.47),
        (1, 15, 0.55),
        (3, 19, 0.55),
        (15, 16, 0.10),
    ] {
        let length_m = (node(&model, b) - node(&model, a)).norm();
        assert_relative_eq!(length_m, size_m, epsilon = 1e-12);
    }
    assert_relative_eq!(
        node(&model, 1).y - node(&model, 10).y,
        0.61,
        epsilon = 1e-12
    );
    // The neck opening is the top edge of the outline between the shoulders.
    let top: Vec<&Point2> = model
        .outline
        .iter()
        .filter(|p| (p.y - 0.61).abs() < 1e-12 && p.x.abs() < 0.2)
        .collect();
    assert_eq!(top.len(), 2);
    assert_relative_eq!((top[0] - top[1]).norm(), 0.18, epsilon = 1e-12);
}

#[test]
fn parts_follow_the_paper_numbering() {
    let model = build(Style::Pullover, &[]).unwrap();
    assert_eq!(model.part("left_shoulder"), Some(NodeId(1)));
    assert_eq!(model.part("right_shoulder"), Some(NodeId(3)));
    assert_eq!(model.part("left_hem_corner"), Some(NodeId(10)));
    assert_eq!(model.part("right_cuff"), Some(NodeId(19)));
    // The paper's mirrored states: 3, 6, 9, 12, 17, 18, 19, 20 mirror
    // 1, 4, 7, 10, 13..16.
    let left = [1, 4, 7, 10, 13, 14, 15, 16];
    let right = [3, 6, 9, 12, 17, 18, 19, 20];
    for (a, b) in left.into_iter().zip(right) {
        assert_eq!(model.mirror[NodeId(a).index()], NodeId(b));
        assert_eq!(model.mirror[NodeId(b).index()], NodeId(a));
    }
    for middle in [2, 5, 8, 11] {
        assert_eq!(model.mirror[NodeId(middle).index()], NodeId(middle));
    }
    // Triangle 1-2-4 is the patch beside shoulder node 1.
    assert!(model.triangles.iter().any(|t| {
        let mut t = t.map(|i| i + 1);
        t.sort_unstable();
        t == [1, 2, 4]
    }));
}

#[test]
fn every_style_is_consistent() {
    for style in Style::ALL {
        let model = build(style, &[]).unwrap();
        // Mirror: an involution that reflects the layout across x = 0.
        for (i, m) in model.mirror.iter().enumerate() {
            assert_eq!(model.mirror[m.index()], NodeId::from_index(i), "{style}");
            let (p, q) = (model.nodes[i], model.nodes[m.index()]);
            assert_relative_eq!(p.x, -q.x, epsilon = 1e-12);
            assert_relative_eq!(p.y, q.y, epsilon = 1e-12);
        }
        // Triangles counter-clockwise, covering the outline's area closely.
        let mesh_area: f64 = model
            .triangles
            .iter()
            .map(|&[a, b, c]| {
                let (a, b, c) = (model.nodes[a], model.nodes[b], model.nodes[c]);
                0.5 * (b - a).perp(&(c - a))
            })
            .inspect(|&area| assert!(area > 0.0, "{style}: clockwise triangle"))
            .sum();
        let outline_area = polygon_signed_area(&model.outline);
        assert!(outline_area > 0.0, "{style}: outline not counter-clockwise");
        assert!(
            (mesh_area - outline_area).abs() < 0.05 * outline_area,
            "{style}"
        );
        // Every node on or inside the outline.
        for p in &model.nodes {
            let on_outline = (0..model.outline.len()).any(|i| {
                let (a, b) = (
                    model.outline[i],
                    model.outline[(i + 1) % model.outline.len()],
                );
                let t = ((p - a).dot(&(b - a)) / (b - a).norm_squared()).clamp(0.0, 1.0);
                (a + (b - a) * t - p).norm() < 1e-9
            });
            assert!(
                on_outline || polygon_contains(&model.outline, *p),
                "{style}: {p} outside"
            );
        }
        // Masses sum to area × density; springs never have zero length.
        assert_relative_eq!(
            model.mass_kg(),
            mesh_area * model.material.areal_density_kg_m2,
            epsilon = 1e-12
        );
        assert!(model.springs.iter().all(|s| s.rest_length_m > 1e-3));
        for kind in [
            SpringKind::Structural,
            SpringKind::Shear,
            SpringKind::Bending,
        ] {
            assert!(
                model.springs.iter().any(|s| s.kind == kind),
                "{style}: no {kind:?}"
            );
        }
    }
}

#[test]
fn impossible_sizes_are_refused_naming_the_field() {
    let cases: &[(Style, &str, f64, &str)] = &[
        (Style::Pullover, "trunk_width_m", 0.0, "must be positive"),
        (Style::Pullover, "trunk_length_m", -0.5, "must be positive"),
        (Style::Pullover, "sleeve_length_m", f64::NAN, "not a number"),
        (Style::Pullover, "sleeve_length_m", 3.5, "longer than 3 m"),
        // A 0.5 mm pullover: a unit slip, not a garment.
        (
            Style::Pullover,
            "trunk_width_m",
            0.0005,
            "shorter than 0.01 m",
        ),
        (
            Style::Pullover,
            "neck_width_m",
            0.6,
            "less than trunk_width_m",
        ),
        (Style::Trousers, "inseam_m", 1.2, "less than length_m"),
        (Style::Towel, "width_m", f64::INFINITY, "not a number"),
    ];
    for &(style, name, value, why) in cases {
        let message = build(style, &[(name, value)]).unwrap_err().to_string();
        assert!(message.contains(name) && message.contains(why), "{message}");
    }
    let message = build(Style::Pullover, &[("waist_width_m", 0.4)])
        .unwrap_err()
        .to_string();
    assert!(
        message.contains("waist_width_m") && message.contains("trunk_width_m"),
        "{message}"
    );
}

#[test]
fn impossible_materials_are_refused() {
    let mut spec = GarmentSpec::with_defaults(Style::Towel);
    spec.material.areal_density_kg_m2 = -1.0;
    let message = GarmentModel::build(&spec).unwrap_err().to_string();
    assert!(message.contains("areal_density_kg_m2"), "{message}");
    assert!(Material::preset("denim").is_err());
    // Values no cloth has (a unit slip, a typo) are refused too.
    let stiff = Material::stiff();
    let absurd = [
        (
            "areal_density_kg_m2",
            Material {
                areal_density_kg_m2: 1e200,
                ..stiff
            },
        ),
        (
            "stretch_stiffness_n_m",
            Material {
                stretch_stiffness_n_m: 1e-12,
                ..stiff
            },
        ),
        (
            "shear_stiffness_n_m",
            Material {
                shear_stiffness_n_m: 1e300,
                ..stiff
            },
        ),
        (
            "bending_stiffness_n_m",
            Material {
                bending_stiffness_n_m: 40.0,
                ..stiff
            },
        ),
    ];
    for (field, material) in absurd {
        let spec = GarmentSpec {
            material,
            ..GarmentSpec::with_defaults(Style::Pullover)
        };
        let message = GarmentModel::build(&spec).unwrap_err().to_string();
        assert!(
            message.contains(field) && message.contains("outside"),
            "{message}"
        );
    }
    for name in Material::PRESETS {
        assert_eq!(Material::preset(name).unwrap().validate(), Ok(()), "{name}");
    }
}

#[test]
fn the_measured_fabrics_are_two_layers_and_bend_as_their_kind_does() {
    // Cantilever bending length (B / ρg)^⅓ per layer, cm: knits bend under
    // their weight within 1–3 cm, a woven for trousers stands farther out.
    let length_cm =
        |m: &Material| 100.0 * (m.bending_stiffness_n_m / (m.areal_density_kg_m2 * 9.81)).cbrt();
    let tshirt = Material::tshirt_knit();
    assert_eq!(tshirt.areal_density_kg_m2, 2.0 * 0.187);
    for (name, low, high) in [
        ("tshirt-knit", 1.0, 2.0),
        ("sweater-knit", 1.0, 2.5),
        ("trousers-woven", 2.0, 3.0),
    ] {
        let length = length_cm(&Material::preset(name).unwrap());
        assert!((low..high).contains(&length), "{name}: {length} cm");
    }
    // The knits stretch far more easily than the woven.
    assert!(Material::trousers_woven().stretch_stiffness_n_m > 30.0 * tshirt.stretch_stiffness_n_m);
    let message = Material::preset("denim").unwrap_err().to_string();
    assert!(message.contains("tshirt-knit"), "{message}");
}

#[test]
fn size_errors_print_extreme_values_readably() {
    let message = build(Style::Pullover, &[("trunk_width_m", 1e300)])
        .unwrap_err()
        .to_string();
    assert!(message.contains("= 1e300 m"), "{message}");
}

#[test]
fn perturbed_sizes_stay_within_the_error_and_follow_the_seed() {
    let spec = GarmentSpec::with_defaults(Style::Pullover);
    let a = spec.perturbed(0.03, 7).unwrap();
    assert_eq!(a, spec.perturbed(0.03, 7).unwrap());
    assert_ne!(a, spec.perturbed(0.03, 8).unwrap());
    for ((name, true_m), (_, measured_m)) in spec.sizes.iter().zip(a.sizes.iter()) {
        let e = measured_m / true_m - 1.0;
        assert!(e.abs() <= 0.03 + 1e-12 && e != 0.0, "{name}: {e}");
    }
    assert_eq!(spec.perturbed(0.0, 7).unwrap(), spec);
}

/// The paper grasps a shoulder across the shoulder line 1-2, fingers
/// pointing down the trunk (1 → 4); a hem corner across the hem, a cuff
/// across the cuff.
#[test]
fn parts_are_grasped_across_the_edge_the_paper_names() {
    let g = GarmentModel::build(&GarmentSpec::with_defaults(Style::Pullover)).unwrap();
    let edge = |name: &str| g.grasp_edge(g.part(name).unwrap()).unwrap();
    let direction = |a: usize, b: usize| (g.nodes[b - 1] - g.nodes[a - 1]).normalize();
    let shoulder = edge("left_shoulder");
    assert!(shoulder.along.y.abs() < 1e-9 && shoulder.along.x > 0.0);
    assert!(shoulder.into.dot(&direction(1, 4)) > 1.0 - 1e-9);
    let right = edge("right_shoulder");
    assert!(right.along.x < 0.0 && right.into.dot(&direction(3, 6)) > 1.0 - 1e-9);
    let hem = edge("left_hem_corner");
    assert!(hem.along.dot(&direction(10, 11)) > 1.0 - 1e-9);
    assert!(hem.into.dot(&direction(10, 7)) > 1.0 - 1e-9);
    let cuff = edge("left_cuff");
    assert!(cuff.along.dot(&direction(15, 16)) > 1.0 - 1e-9);
    for e in [shoulder, right, hem, cuff] {
        assert!((e.along.norm() - 1.0).abs() < 1e-12 && e.along.dot(&e.into).abs() < 1e-12);
    }
    // A node inside the outline has no edge to be grasped across.
    assert!(g.grasp_edge(drape_geom::NodeId::from_index(4)).is_none());
}

#[test]
fn a_pullover_is_open_at_the_hem_the_cuffs_and_the_neck_and_sewn_elsewhere() {
    let model = build(Style::Pullover, &[]).unwrap();
    let n = model.outline.len();
    assert_eq!(model.sewn.len(), n);
    let open_length: f64 = (0..n)
        .filter(|&i| !model.sewn[i])
        .map(|i| (model.outline[(i + 1) % n] - model.outline[i]).norm())
        .sum();
    let sizes = |name: &str| model.sizes.get(name);
    // The neckline runs from corner to corner through the neck's dip.
    let neck_half = (0.25f64 * 0.25 + 0.5 * 0.5).sqrt() * sizes("neck_width_m");
    let expected = sizes("trunk_width_m") + 2.0 * sizes("sleeve_width_m") + 2.0 * neck_half;
    assert!(
        (open_length - expected).abs() < 1e-9,
        "open {open_length} m, expected {expected} m"
    );
    // Each shoulder (from the neck's corner to the shoulder node) is a seam.
    for shoulder in [1, 3] {
        let p = node(&model, shoulder);
        let at = model.outline.iter().position(|q| *q == p).unwrap();
        let toward_neck = if shoulder == 1 { (at + n - 1) % n } else { at };
        assert!(model.sewn[toward_neck], "shoulder {shoulder}");
    }
    // Front and back are one outline mirrored, so the seams are symmetric.
    let mirrored = |p: Point2| Point2::new(-p.x, p.y);
    for i in 0..n {
        let (a, b) = (
            mirrored(model.outline[i]),
            mirrored(model.outline[(i + 1) % n]),
        );
        let j = (0..n)
            .find(|&j| {
                let (c, d) = (model.outline[j], model.outline[(j + 1) % n]);
                (a - d).norm() < 1e-12 && (b - c).norm() < 1e-12
            })
            .unwrap();
        assert_eq!(model.sewn[i], model.sewn[j], "edge {i} and its mirror {j}");
    }
    let towel = build(Style::Towel, &[]).unwrap();
    assert!(towel.sewn.iter().all(|s| !s), "a towel is one layer");
}
