//! `drape garment` and `drape predict`, run as a user runs them.

mod common;

use common::{drape, temp_dir};

/// The arguments of `drape garment --style STYLE OPTIONS... --out OUT`.
fn garment_args<'a>(style: &'a str, options: &[&'a str], out: &'a str) -> Vec<&'a str> {
    [&["garment", "--style", style], options, &["--out", out]].concat()
}

/// The arguments of `drape predict --garment GARMENT --out OUT OPTIONS...`.
fn predict_args<'a>(garment: &'a str, out: &'a str, options: &[&'a str]) -> Vec<&'a str> {
    [&["predict", "--garment", garment, "--out", out], options].concat()
}

#[test]
fn garment_then_predict_writes_the_set_and_its_figure() {
    let tmp = temp_dir("predict");
    let dir = tmp.path();
    let garment = dir.join("g.json").display().to_string();
    let (ok, stdout, stderr) = drape(&garment_args(
        "pullover",
        &["--size", "trunk_width_m=0.5"],
        &garment,
    ));
    assert!(ok, "{stderr}");
    assert!(stdout.contains("20 nodes"), "{stdout}");
    let out = dir.join("pred").display().to_string();
    let (ok, stdout, stderr) = drape(&predict_args(&garment, &out, &["--shapes", "1"]));
    assert!(ok, "{stderr}");
    assert!(stdout.contains("(20 holds)"), "{stdout}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("pred/prediction.json")).unwrap())
            .unwrap();
    assert_eq!(json["format"], "drape.prediction/1");
    assert_eq!(json["garment"]["sizes"]["trunk_width_m"], 0.5);
    let states = json["states"].as_array().unwrap();
    // A state per node, then the other folds of holds on the middle line.
    assert!((20..=24).contains(&states.len()), "{}", states.len());
    assert_eq!(states[4]["state"], 5);
    assert_eq!(states[4]["held"], "node:5");
    assert_eq!(states[4]["nodes"].as_array().unwrap().len(), 20);
    let svg = std::fs::read_to_string(dir.join("pred/prediction.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("state node:20"));

    // By default several lifts per hold: more states, each hold's shares
    // summing to 1, and the figure titles a hold's shapes with their shares.
    let out = dir.join("pred3").display().to_string();
    let (ok, _, stderr) = drape(&predict_args(&garment, &out, &[]));
    assert!(ok, "{stderr}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("pred3/prediction.json")).unwrap())
            .unwrap();
    let several = json["states"].as_array().unwrap();
    assert!(several.len() > states.len(), "{}", several.len());
    for node in 1..=20 {
        let held = format!("node:{node}");
        let share: f64 = (several.iter())
            .filter(|s| s["held"] == held.as_str())
            .map(|s| s["share"].as_f64().unwrap())
            .sum();
        assert!((share - 1.0).abs() < 1e-9, "{held}: {share}");
    }
    let svg = std::fs::read_to_string(dir.join("pred3/prediction.svg")).unwrap();
    assert!(
        svg.contains(" %)</text>"),
        "no hold with several shapes titled"
    );
}

#[test]
fn the_cloth_model_predicts_a_towel_hanging_below_each_held_node() {
    let tmp = temp_dir("predict-cloth");
    let dir = tmp.path();
    let garment = dir.join("g.json").display().to_string();
    let (ok, _, stderr) = drape(&garment_args("towel", &[], &garment));
    assert!(ok, "{stderr}");
    let out = dir.join("pred").display().to_string();
    let (ok, stdout, stderr) = drape(&predict_args(&garment, &out, &["--model", "cloth"]));
    assert!(ok, "{stderr}");
    // Every hold of the towel as described and as variants of its sizes,
    // those that hang alike one state (a hold on the middle line may hang
    // to either side: up to two shapes a garment).
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("pred/prediction.json")).unwrap())
            .unwrap();
    let states = json["states"].as_array().unwrap();
    let n = states.len();
    assert!(
        (12..=2 * 12 * drape_predict::cloth_model::CLOTH_MODEL_VARIANTS).contains(&n)
            && stdout.contains(&format!("{n} states (12 holds)"))
            && stdout.contains("0 unconverged"),
        "{stdout}"
    );
    for (k, state) in states.iter().enumerate() {
        let held = state["held"].as_str().unwrap();
        assert!(
            k >= 12 || held == format!("node:{}", k + 1),
            "{held} at {k}"
        );
        let k = held.trim_start_matches("node:").parse::<usize>().unwrap() - 1;
        assert!(
            state["surface"]["triangles"]
                .as_array()
                .is_some_and(|t| !t.is_empty())
        );
        let nodes = state["nodes"].as_array().unwrap();
        let height = |p: &serde_json::Value| p[2].as_f64().unwrap();
        // The held node at the grip, the towel below it (+Z down).
        assert!(height(&nodes[k]).abs() < 0.01, "{state}");
        assert!(nodes.iter().any(|p| height(p) > 0.3), "{state}");
    }
}

#[test]
fn bad_input_gives_one_line_and_a_nonzero_exit() {
    let tmp = temp_dir("bad");
    let dir = tmp.path();
    let garment = dir.join("g.json").display().to_string();
    let garment_with = |style, option, value| garment_args(style, &[option, value], &garment);
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (garment_args("poncho", &[], &garment), "poncho"),
        (
            garment_with("pullover", "--size", "trunk_width_m=-1"),
            "trunk_width_m",
        ),
        (
            garment_with("pullover", "--size", "trunk_width_m"),
            "NAME=METRES",
        ),
        (
            garment_with("pullover", "--size", "sleeve_length_m=long"),
            "sleeve_length_m",
        ),
        (
            garment_with("towel", "--size", "sleeve_length_m=0.5"),
            "sleeve_length_m",
        ),
        (garment_with("pullover", "--material", "denim"), "denim"),
        (
            predict_args("/nonexistent/g.json", &garment, &[]),
            "/nonexistent/g.json",
        ),
    ];
    let shapes = |n| predict_args(&garment, &garment, &["--shapes", n]);
    let cases = cases.into_iter().chain([
        (shapes("0"), "--shapes: 0 shapes per hold: give 1 to 64"),
        (shapes("1000000"), "1000000 shapes per hold"),
    ]);
    for (args, needle) in cases {
        let (ok, _, stderr) = drape(&args);
        assert!(!ok, "{args:?} succeeded");
        assert_eq!(stderr.trim().lines().count(), 1, "{args:?}: {stderr}");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
    }
    std::fs::write(&garment, "{\"format\": \"drape.garment/1\", \"style\":").unwrap();
    let (ok, _, stderr) = drape(&predict_args(&garment, dir.to_str().unwrap(), &[]));
    assert!(!ok && stderr.contains("not valid JSON"), "{stderr}");
}

fn pattern_file(name: &str) -> String {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/garment_patterns")
        .join(name)
        .display()
        .to_string()
}

/// A garment from a real sewing pattern takes the pattern's measured sizes,
/// but for those given on the command line; a pattern the style's model
/// cannot take is refused, naming the pattern and the size at fault.
#[test]
fn garment_from_a_pattern_takes_its_sizes() {
    let tmp = temp_dir("pattern");
    let garment = tmp.path().join("g.json").display().to_string();
    let pattern = pattern_file("pullover_longsleeve_specification.json");
    let (ok, stdout, stderr) = drape(&garment_args(
        "pullover",
        &["--pattern", &pattern, "--size", "sleeve_width_m=0.15"],
        &garment,
    ));
    assert!(ok, "{stderr}");
    assert!(stdout.contains("8 panels, 16 seams"), "{stdout}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&garment).unwrap()).unwrap();
    let sizes = &json["sizes"];
    assert!((sizes["trunk_width_m"].as_f64().unwrap() - 0.5477283).abs() < 1e-6);
    assert_eq!(sizes["sleeve_width_m"], 0.15);

    let trousers = pattern_file("trousers_specification.json");
    let (ok, _, stderr) = drape(&garment_args(
        "trousers",
        &["--pattern", &trousers],
        &garment,
    ));
    assert!(!ok);
    assert!(stderr.contains("trousers_specification.json") && stderr.contains("leg_width_m"));
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
}
