//! How far a hold's hanging shape moves when the garment lay ruffled on the
//! table (`drape scene --ruffle`) instead of flat: the RMS distance at the
//! coarse nodes, metres, for ruffle seeds 1 to 3:
//! `cargo run --release -p drape-world --example ruffle -- stiff node:10 node:5 ...`.

use drape_garment::{GarmentModel, GarmentSpec, HoldSpec, Material, Style};
use drape_geom::Point3;
use drape_world::{RUFFLE_AMPLITUDE_M, Ruffle, World, WorldParams};

fn hanging_nodes(
    spec: &GarmentSpec,
    hold: HoldSpec,
    ruffle: Option<Ruffle>,
) -> Result<Vec<Point3>, Box<dyn std::error::Error>> {
    let params = WorldParams {
        ruffle,
        ..WorldParams::default()
    };
    let mut world = World::new(GarmentModel::build(spec)?, &params)?;
    world.hold(hold)?;
    Ok((0..world.garment.nodes.len())
        .map(|k| world.node_position(k))
        .collect())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut spec = GarmentSpec::with_defaults(Style::Pullover);
    spec.material = Material::preset(args.first().map_or("stiff", String::as_str))?;
    for hold in args.iter().skip(1) {
        let hold: HoldSpec = hold.parse()?;
        let flat = hanging_nodes(&spec, hold, None)?;
        let mut line = format!("{hold}:");
        for seed in 1..=3 {
            let ruffle = Ruffle {
                amplitude_m: RUFFLE_AMPLITUDE_M,
                seed,
            };
            let ruffled = hanging_nodes(&spec, hold, Some(ruffle))?;
            let sum: f64 = flat
                .iter()
                .zip(&ruffled)
                .map(|(a, b)| (a - b).norm_squared())
                .sum();
            line += &format!(" {:.3}", (sum / flat.len() as f64).sqrt());
        }
        println!("{line}");
    }
    Ok(())
}
