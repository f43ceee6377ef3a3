//! GarmentCode's sewing patterns: the curves and placements against
//! GarmentCode's own sampling of them, the seams, the sizes a pattern's
//! garment measures, and the patterns that are refused.

use std::path::PathBuf;

use approx::assert_relative_eq;
use drape_garment::pattern::EdgeRef;
use drape_garment::{Pattern, PatternError, Style};
use drape_geom::{Point2, Point3};
use drape_io::file_error::FileError;
use drape_io::pattern::{pattern_from_value, read_pattern};
use serde_json::Value;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/garment_patterns")
        .join(name)
}

fn json(name: &str) -> Value {
    serde_json::from_str(&std::fs::read_to_string(fixture(name)).unwrap()).unwrap()
}

fn pattern(garment: &str) -> Pattern {
    read_pattern(fixture(&format!("{garment}_specification.json"))).unwrap()
}

fn points(value: &Value, scale: f64) -> Vec<Vec<f64>> {
    value
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            p.as_array()
                .unwrap()
                .iter()
                .map(|c| c.as_f64().unwrap() * scale)
                .collect()
        })
        .collect()
}

/// Every point GarmentCode sampled on an edge (16 per curve, centimetres
/// rounded to 1e-6) lies on our curve, and placed around the body it is
/// where GarmentCode placed it. GarmentCode does not sample evenly in the
/// curve's parameter, so each sample is compared with the nearest point of
/// a dense sampling of ours.
#[test]
fn curves_and_placements_match_garmentcodes_own_sampling() {
    for garment in ["pullover_longsleeve", "trousers"] {
        let pattern = pattern(garment);
        let reference = json(&format!("{garment}_polylines.json"));
        let mut curves = 0;
        for panel in &pattern.panels {
            let edges = reference["panels"][&panel.name]["edges"]
                .as_array()
                .unwrap();
            assert_eq!(edges.len(), panel.edges.len(), "{}", panel.name);
            for (k, edge) in panel.edges.iter().enumerate() {
                let dense = edge.polyline(&panel.vertices, 4000);
                let flat = points(&edges[k]["points_2d_cm"], 0.01);
                let placed = points(&edges[k]["points_3d_cm"], 0.01);
                curves += usize::from(flat.len() > 2);
                for (p, q) in flat.iter().zip(&placed) {
                    let p = Point2::new(p[0], p[1]);
                    let nearest = dense
                        .iter()
                        .min_by(|a, b| (*a - p).norm().total_cmp(&(*b - p).norm()))
                        .unwrap();
                    assert!(
                        (nearest - p).norm() < 1e-4,
                        "{garment} {} edge {k}: {p} is {} m off our curve",
                        panel.name,
                        (nearest - p).norm()
                    );
                    let ours = panel.placement * Point3::new(p.x, p.y, 0.0);
                    assert_relative_eq!(ours, Point3::new(q[0], q[1], q[2]), epsilon = 1e-7);
                }
                // The ends are the panel's vertices.
                assert_relative_eq!(dense[0], panel.vertices[edge.ends[0]], epsilon = 1e-12);
                assert_relative_eq!(dense[4000], panel.vertices[edge.ends[1]], epsilon = 1e-9);
            }
        }
        assert!(curves >= 8, "{garment}: only {curves} curved edges checked");
    }
}

/// A pullover's seams are plain (each pair of edges of one length, to the
/// 0.05-0.09 cm that GarmentCode's own drafting leaves); the trousers'
/// gather up to 10 %.
#[test]
fn seams_join_edges_of_one_length_but_for_their_ease() {
    let pullover = pattern("pullover_longsleeve");
    assert_eq!((pullover.panels.len(), pullover.stitches.len()), (8, 16));
    for s in 0..pullover.stitches.len() {
        assert!(
            pullover.ease(s) < 0.005,
            "stitch {s}: ease {}",
            pullover.ease(s)
        );
    }
    let trousers = pattern("trousers");
    let ease: Vec<f64> = (0..trousers.stitches.len())
        .map(|s| trousers.ease(s))
        .collect();
    let gathered = ease.iter().filter(|&&e| e > 0.01).count();
    let most = ease.iter().cloned().fold(0.0, f64::max);
    assert!(gathered >= 1 && (0.05..0.15).contains(&most), "{ease:?}");
}

/// The sizes measured off a pattern, against the same sizes read by hand off
/// the pattern's vertices (in cm): the pullover's front torso halves are
/// 27.386415 wide, its shoulder seams reach 49.963063 above the hem, the
/// collar meets them 10.8188 from the middle, a sleeve's top seam is 53.9697
/// long and its front and back cuff edges are each 21.059046. The collar is
/// an arc of radius 11.564127 centred on the middle line, so the neck opening
/// is twice that wide.
#[test]
fn a_pullovers_sizes_are_its_patterns_measurements() {
    let sizes = pattern("pullover_longsleeve")
        .sizes(Style::Pullover)
        .unwrap();
    let expected = [
        ("trunk_width_m", 2.0 * 27.386415),
        ("trunk_length_m", 49.963063),
        ("sleeve_length_m", 53.9697),
        ("sleeve_width_m", 21.059046),
        ("neck_width_m", 2.0 * 11.564127),
    ];
    for (name, cm) in expected {
        assert_relative_eq!(sizes.get(name), cm / 100.0, epsilon = 1e-5);
    }
    // The T-shirt is the same bodice with short sleeves.
    let tshirt = pattern("tshirt").sizes(Style::Tshirt).unwrap();
    assert_relative_eq!(
        tshirt.get("trunk_width_m"),
        sizes.get("trunk_width_m"),
        epsilon = 1e-9
    );
    assert!(tshirt.get("sleeve_length_m") < 0.5 * sizes.get("sleeve_length_m"));
}

/// Trousers, by hand off the vertices (cm): the waistband's front and back
/// are 45.198 and 39.1358 long (the mean body's 84.33 cm waist) and 4.7
/// high, a front leg 108.8 high, its crotch point 76.5 above its hem, and the
/// hems 28.4 (front) and 32.8 (back) wide. Laid flat, these wide legs are
/// wider than half the waist, which the trousers' model cannot take.
#[test]
fn trousers_measurements_are_their_patterns() {
    let spec = json("trousers_specification.json");
    let panel = |name: &str| spec["pattern"]["panels"][name]["vertices"].clone();
    let (band, back_band) = (panel("wb_front"), panel("wb_back"));
    let (leg, back) = (panel("pant_f_r"), panel("pant_b_r"));
    let v = |list: &Value, i: usize, c: usize| list[i][c].as_f64().unwrap();
    let trousers = pattern("trousers");
    let measured: std::collections::BTreeMap<String, f64> = trousers
        .measurements(Style::Trousers)
        .unwrap()
        .into_iter()
        .collect();
    let expected = [
        (
            "waist_width_m",
            0.5 * (v(&band, 2, 0) + v(&back_band, 2, 0)),
        ),
        ("length_m", v(&leg, 4, 1) + v(&band, 3, 1)),
        ("inseam_m", v(&leg, 2, 1)),
        ("leg_width_m", 0.5 * (v(&leg, 1, 0) + v(&back, 12, 0))),
    ];
    for (name, cm) in expected {
        assert_relative_eq!(measured[name], cm / 100.0, epsilon = 1e-9);
    }
    assert!(matches!(
        trousers.sizes(Style::Trousers),
        Err(PatternError::Sizes(drape_garment::GarmentError::BadSize { name, .. })) if name == "leg_width_m"
    ));
}

fn refused(edit: impl FnOnce(&mut Value)) -> FileError {
    let mut spec = json("pullover_longsleeve_specification.json");
    edit(&mut spec);
    pattern_from_value("edited.json", &spec).unwrap_err()
}

fn pattern_error(error: FileError) -> PatternError {
    match error {
        FileError::Pattern { source, .. } => source,
        other => panic!("not a pattern error: {other}"),
    }
}

#[test]
fn a_pattern_missing_a_panel_is_refused() {
    // Gone from the panels but still in the order: the order names it.
    let error = refused(|spec| {
        spec["pattern"]["panels"]
            .as_object_mut()
            .unwrap()
            .remove("left_sleeve_b");
    });
    assert!(
        matches!(&error, FileError::Field { field, reason, .. }
            if field == "pattern.panel_order" && reason.contains("left_sleeve_b")),
        "{error}"
    );
    // Gone from both: a stitch names it.
    let error = refused(|spec| {
        spec["pattern"]["panels"]
            .as_object_mut()
            .unwrap()
            .remove("left_sleeve_b");
        let order = spec["pattern"]["panel_order"].as_array_mut().unwrap();
        order.retain(|n| n != "left_sleeve_b");
    });
    assert!(
        matches!(pattern_error(error), PatternError::MissingPanel { name, .. } if name == "left_sleeve_b")
    );
}

#[test]
fn a_seam_whose_edges_do_not_match_is_refused() {
    // The left front sleeve twice as long: its seams to the back sleeve and
    // the torso no longer fit.
    let error = refused(|spec| {
        for vertex in spec["pattern"]["panels"]["left_sleeve_f"]["vertices"]
            .as_array_mut()
            .unwrap()
        {
            vertex[0] = (vertex[0].as_f64().unwrap() * 2.0).into();
        }
    });
    let PatternError::Mismatch { a, b, a_m, b_m, .. } = pattern_error(error) else {
        panic!("not a mismatch");
    };
    assert!(a.starts_with("left_sleeve_f") || b.starts_with("left_sleeve_f"));
    assert!(a_m.max(b_m) > 1.5 * a_m.min(b_m));
    // An edge index beyond the panel's edges.
    let error = refused(|spec| spec["pattern"]["stitches"][0][0]["edge"] = 9.into());
    assert!(matches!(
        pattern_error(error),
        PatternError::MissingEdge {
            edge: 9,
            count: 4,
            ..
        }
    ));
}

#[test]
fn a_panel_that_is_not_a_closed_loop_is_refused() {
    let error = refused(|spec| {
        spec["pattern"]["panels"]["right_ftorso"]["edges"][2]["endpoints"] =
            serde_json::json!([2, 4]);
    });
    assert!(matches!(
        pattern_error(error),
        PatternError::OpenLoop { edge: 3, .. }
    ));
    let error = refused(|spec| spec["properties"]["units_in_meter"] = 0.into());
    assert!(
        matches!(error, FileError::Field { field, .. } if field == "properties.units_in_meter")
    );
}

#[test]
fn an_edge_sewn_twice_is_refused() {
    let error = refused(|spec| {
        let first = spec["pattern"]["stitches"][0].clone();
        spec["pattern"]["stitches"]
            .as_array_mut()
            .unwrap()
            .push(first);
    });
    assert!(matches!(
        pattern_error(error),
        PatternError::SewnTwice { stitch: 16, .. }
    ));
}

#[test]
fn a_style_the_pattern_does_not_make_is_refused() {
    let pullover = pattern("pullover_longsleeve");
    assert!(matches!(
        pullover.sizes(Style::Trousers),
        Err(PatternError::MissingRole { key: "pant_f", .. })
    ));
    assert!(matches!(
        pullover.sizes(Style::Towel),
        Err(PatternError::Style(Style::Towel))
    ));
}

/// The front torso's collar and hem are open; its centre, shoulder, armhole
/// and side edges are sewn.
#[test]
fn the_open_edges_are_the_unstitched_ones() {
    let pullover = pattern("pullover_longsleeve");
    let panel = pullover
        .panels
        .iter()
        .position(|p| p.name == "right_ftorso")
        .unwrap();
    let open: Vec<usize> = (0..7)
        .filter(|&edge| !pullover.is_sewn(EdgeRef { panel, edge }))
        .collect();
    assert_eq!(open, [1, 6]);
}
