//! Garment and prediction files: round trips, and bad files refused with a
//! message naming the field.

use std::path::PathBuf;

use drape_garment::{GarmentSpec, Material, Style};
use drape_geom::Vector3;
use drape_io::garment::{garment_from_value, read_garment, write_garment};
use drape_io::prediction::{read_prediction, write_prediction};
use drape_predict::{Holds, Surface, predict};
use serde_json::json;
use tempfile::TempDir;

mod common;

use common::temp_dir;

/// The path of a file `name` in the scratch folder `dir`.
fn temp(dir: &TempDir, name: &str) -> PathBuf {
    dir.path().join(name)
}

#[test]
fn garment_files_round_trip() {
    let mut soft_trousers = GarmentSpec::with_defaults(Style::Trousers);
    soft_trousers.material = Material::soft();
    let mut custom = GarmentSpec::with_defaults(Style::Pullover);
    custom.material.bending_stiffness_n_m = 1e-5;
    let dir = temp_dir("garment-round-trip");
    for (k, spec) in [
        GarmentSpec::with_defaults(Style::Pullover),
        soft_trousers,
        custom,
    ]
    .iter()
    .enumerate()
    {
        let path = temp(&dir, &format!("garment{k}.json"));
        write_garment(&path, spec).unwrap();
        assert_eq!(&read_garment(&path).unwrap(), spec);
    }
}

#[test]
fn missing_sizes_and_material_take_the_defaults() {
    let spec = garment_from_value("g.json", &json!({"format": "drape.garment/1", "style": "pullover", "sizes": {"trunk_width_m": 0.45}})).unwrap();
    assert_eq!(spec.sizes.get("trunk_width_m"), 0.45);
    assert_eq!(
        spec.sizes.get("sleeve_length_m"),
        GarmentSpec::with_defaults(Style::Pullover)
            .sizes
            .get("sleeve_length_m")
    );
    assert_eq!(spec.material, Material::stiff());
}

#[test]
fn bad_garment_files_are_refused_naming_the_field() {
    let cases = [
        (json!({"style": "pullover"}), "format"),
        (
            json!({"format": "drape.rig/1", "style": "pullover"}),
            "format",
        ),
        (json!({"format": "drape.garment/1"}), "style"),
        (
            json!({"format": "drape.garment/1", "style": "poncho"}),
            "style",
        ),
        (json!({"format": "drape.garment/1", "style": 3}), "style"),
        (
            json!({"format": "drape.garment/1", "style": "pullover", "sizes": {"trunk_width_m": -1}}),
            "trunk_width_m",
        ),
        (
            json!({"format": "drape.garment/1", "style": "pullover", "sizes": {"trunk_width_m": "wide"}}),
            "sizes.trunk_width_m",
        ),
        (
            json!({"format": "drape.garment/1", "style": "pullover", "sizes": {"inseam_m": 0.7}}),
            "inseam_m",
        ),
        (
            json!({"format": "drape.garment/1", "style": "pullover", "sizes": {"sleeve_length_m": 3.2}}),
            "sleeve_length_m",
        ),
        (
            json!({"format": "drape.garment/1", "style": "pullover", "sizes": [0.5]}),
            "sizes",
        ),
        (
            json!({"format": "drape.garment/1", "style": "pullover", "material": "denim"}),
            "material",
        ),
        (
            json!({"format": "drape.garment/1", "style": "pullover", "material": {"areal_density_kg_m2": 0.3}}),
            "material.stretch_stiffness_n_m",
        ),
        (
            json!({"format": "drape.garment/1", "style": "pullover", "material": {"areal_density_kg_m2": 0.0, "stretch_stiffness_n_m": 1.0, "shear_stiffness_n_m": 1.0, "bending_stiffness_n_m": 1.0}}),
            "areal_density_kg_m2",
        ),
        (
            json!({"format": "drape.garment/1", "style": "pullover", "material": {"areal_density_kg_m2": 1e200, "stretch_stiffness_n_m": 2000.0, "shear_stiffness_n_m": 200.0, "bending_stiffness_n_m": 4e-4}}),
            "areal_density_kg_m2",
        ),
        (
            json!({"format": "drape.garment/1", "style": "pullover", "material": {"areal_density_kg_m2": 0.5, "stretch_stiffness_n_m": 1e300, "shear_stiffness_n_m": 200.0, "bending_stiffness_n_m": 4e-4}}),
            "stretch_stiffness_n_m",
        ),
    ];
    for (value, field) in cases {
        let message = garment_from_value("g.json", &value)
            .unwrap_err()
            .to_string();
        assert!(
            message.contains(field) && message.starts_with("g.json"),
            "{value}: {message}"
        );
    }
}

#[test]
fn unreadable_garment_files_are_refused() {
    let missing = read_garment("/nonexistent/garment.json")
        .unwrap_err()
        .to_string();
    assert!(missing.contains("/nonexistent/garment.json"), "{missing}");
    let dir = temp_dir("garment-unreadable");
    let path = temp(&dir, "truncated.json");
    std::fs::write(&path, r#"{"format": "drape.garment/1", "style": "pull"#).unwrap();
    let truncated = read_garment(&path).unwrap_err().to_string();
    assert!(truncated.contains("not valid JSON"), "{truncated}");
}

#[test]
fn prediction_files_round_trip_and_check_their_garment() {
    let set = predict(
        &GarmentSpec::with_defaults(Style::Towel),
        Holds::NodesAndMidpoints,
        true,
    )
    .unwrap();
    let dir = temp_dir("prediction-round-trip");
    let path = temp(&dir, "prediction.json");
    write_prediction(&path, &set).unwrap();
    let back = read_prediction(&path).unwrap();
    assert_eq!(back.garment, set.garment);
    assert_eq!(back.states.len(), set.states.len());
    for (a, b) in back.states.iter().zip(&set.states) {
        assert_eq!(a.held, b.held);
        assert_eq!(a.nodes, b.nodes);
        assert_eq!(a.surface, None);
    }
    // A state's surface (the cloth model's mesh) round-trips too, and one
    // whose triangles name a vertex it lacks is refused.
    let mut with_surface = set.clone();
    let first = &mut with_surface.states[0];
    first.surface = Some(Surface {
        vertices: first
            .nodes
            .iter()
            .map(|p| p + Vector3::new(0.0, 0.01, 0.0))
            .collect(),
        triangles: vec![[0, 1, 2], [2, 3, 0]],
    });
    write_prediction(&path, &with_surface).unwrap();
    assert_eq!(read_prediction(&path).unwrap().states, with_surface.states);
    let mut broken: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    broken["states"][0]["surface"]["triangles"][1] = json!([2, 3, 99]);
    std::fs::write(&path, broken.to_string()).unwrap();
    let message = read_prediction(&path).unwrap_err().to_string();
    assert!(message.contains("states[0].surface"), "{message}");
    // A state with the wrong number of nodes is refused.
    let mut value: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    value["states"][0]["nodes"].as_array_mut().unwrap().pop();
    std::fs::write(&path, value.to_string()).unwrap();
    let message = read_prediction(&path).unwrap_err().to_string();
    assert!(message.contains("states[0].nodes"), "{message}");
    // A hold given twice is two shapes of it (the cloth model's variants).
    write_prediction(&path, &set).unwrap();
    let mut twice: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let first = twice["states"][1].clone();
    twice["states"].as_array_mut().unwrap().push(first);
    std::fs::write(&path, twice.to_string()).unwrap();
    let back = read_prediction(&path).unwrap();
    assert_eq!(back.states.last(), Some(&set.states[1]));
    // A set without states is refused: an estimate from it could decide nothing.
    value["states"] = json!([]);
    std::fs::write(&path, value.to_string()).unwrap();
    let message = read_prediction(&path).unwrap_err().to_string();
    assert!(
        message.contains("states") && message.contains("empty"),
        "{message}"
    );
    // A misspelt key anywhere in the file is refused, naming the key meant.
    write_prediction(&path, &with_surface).unwrap();
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let rename =
        |pointer: &str, from: &str, to: &str| common::with_key_renamed(&written, pointer, from, to);
    for (broken, needle) in [
        (
            rename("", "states", "sates"),
            r#"unknown key "sates" (did you mean "states"?)"#,
        ),
        (
            rename("/states/0", "surface", "surfce"),
            r#"unknown key "surfce" in states[0] (did you mean "surface"?)"#,
        ),
        (
            rename("/states/0/diagnostics", "converged", "convergd"),
            r#"unknown key "convergd" in states[0].diagnostics (did you mean "converged"?)"#,
        ),
        (
            rename("/garment", "sizes", "szies"),
            r#"unknown key "szies" (did you mean "sizes"?)"#,
        ),
    ] {
        std::fs::write(&path, broken.to_string()).unwrap();
        let message = read_prediction(&path).unwrap_err().to_string();
        assert!(
            message.contains(needle) && message.contains(&path.display().to_string()),
            "{message}"
        );
    }
}

#[test]
fn misspelt_garment_keys_are_refused_with_the_key_meant() {
    let cases = [
        (
            json!({"format": "drape.garment/1", "style": "pullover", "szies": {"trunk_width_m": 0.45}}),
            r#"g.json: unknown key "szies" (did you mean "sizes"?)"#,
        ),
        (
            json!({"format": "drape.garment/1", "style": "pullover", "materail": "soft"}),
            r#"g.json: unknown key "materail" (did you mean "material"?)"#,
        ),
        (
            json!({"format": "drape.garment/1", "style": "pullover", "sizes": {"trunk_widht_m": 0.45}}),
            r#"g.json: unknown key "trunk_widht_m" in sizes (did you mean "trunk_width_m"?)"#,
        ),
        (
            json!({"format": "drape.garment/1", "style": "pullover", "colour": "red"}),
            r#"g.json: unknown key "colour" (expected one of: format, style, sizes, material)"#,
        ),
    ];
    for (value, expected) in cases {
        let message = garment_from_value("g.json", &value)
            .unwrap_err()
            .to_string();
        assert_eq!(message, expected);
    }
    let mut material = serde_json::to_value(Material::soft()).unwrap();
    let object = material.as_object_mut().unwrap();
    let density = object.remove("areal_density_kg_m2").unwrap();
    object.insert("areal_density_kg_m".into(), density);
    let value = json!({"format": "drape.garment/1", "style": "towel", "material": material});
    let message = garment_from_value("g.json", &value)
        .unwrap_err()
        .to_string();
    assert!(
        message.contains(r#"in material (did you mean "areal_density_kg_m2"?)"#),
        "{message}"
    );
}

#[test]
fn every_garment_drape_writes_reads_back() {
    let dir = temp_dir("garment-written");
    for style in Style::ALL {
        for material in [Material::stiff(), Material::soft()] {
            let mut spec = GarmentSpec::with_defaults(style);
            spec.material = material;
            let path = temp(&dir, &format!("written-{}.json", style.name()));
            write_garment(&path, &spec).unwrap();
            assert_eq!(read_garment(&path).unwrap(), spec);
        }
    }
}
