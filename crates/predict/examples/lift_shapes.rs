//! How many distinct rest shapes a number of lifts finds per hold.
use drape_garment::{GarmentSpec, Material, Style};
use drape_physics::spring_model::HangParams;
use drape_predict::{Holds, predict_shapes};

fn main() {
    let lifts: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(8);
    for material in ["stiff", "soft"] {
        let mut spec = GarmentSpec::with_defaults(Style::Pullover);
        spec.material = Material::preset(material).unwrap();
        let t = std::time::Instant::now();
        let set = predict_shapes(
            &spec,
            Holds::NodesAndMidpoints,
            &HangParams::default(),
            lifts,
            true,
        )
        .unwrap();
        let s = t.elapsed().as_secs_f64();
        let unconverged = set
            .states
            .iter()
            .filter(|s| !s.diagnostics.converged)
            .count();
        println!(
            "{material}: {lifts} lifts: {} states in {s:.2} s, {unconverged} unconverged",
            set.states.len()
        );
        let mut shares: Vec<String> = Vec::new();
        for st in set.states.iter().filter(|s| s.share < 0.999) {
            shares.push(format!("{}={:.2}", st.held, st.share));
        }
        println!("  {}", shares.join(" "));
    }
}
