//! The cell's costly motions on one hold, timed, with the garment's 20
//! nodes after each ([`drape_bench::world::carry_and_hand_over`]), for the
//! drift study of `docs/figures.md`:
//! `cargo run --release -p drape-bench --example carry -- HOLD [stiff|soft] [shift_mm] [OPTION…]`.
//!
//! `shift_mm` moves the hold point by that much along the layout's u axis:
//! the path's own spread when its start is moved (the cell's chaos).
//! Options: `every-newton` sets `RelaxParams::newton_tol` to 0: every time
//! step takes all its Newton iterations, the cell before the early stop;
//! `equilibrium` makes the robot's waits settle to static equilibrium
//! (`Rest::Equilibrium`), the cell before the stated wait; `cap=S` keeps
//! the wait for stillness but caps it at S simulated seconds (`inf`: no
//! cap). One
//! JSON line per stage on stdout: the stage, its wall seconds, the settles'
//! simulated seconds, its factorisations, and the nodes `[x, y, z]` in metres.

use drape_garment::{GarmentModel, GarmentSpec, HoldSpec, Material, Style};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let hold: HoldSpec = args.first().map_or("node:10", String::as_str).parse()?;
    let mut spec = GarmentSpec::with_defaults(Style::Pullover);
    spec.material = Material::preset(args.get(1).map_or("stiff", String::as_str))?;
    let shift_m: f64 = args.get(2).map_or(Ok(0.0), |s| s.parse::<f64>())? * 1e-3;
    let garment = GarmentModel::build(&spec)?;
    let hold = match shift_m {
        0.0 => hold,
        _ => {
            let uv = hold.layout_point(&garment)?;
            format!("uv:{},{}", uv.x + shift_m, uv.y).parse()?
        }
    };
    let mut params = drape_world::WorldParams::default();
    for option in args.iter().skip(3) {
        match option.as_str() {
            "every-newton" => params.relax.newton_tol = 0.0,
            "equilibrium" => params.wait = drape_world::Rest::Equilibrium,
            cap => {
                let cap_s: f64 = cap
                    .strip_prefix("cap=")
                    .ok_or_else(|| format!("unknown option {cap}"))?
                    .parse()?;
                if let drape_world::Rest::Still { window_s, .. } = params.wait {
                    params.wait = drape_world::Rest::Still { window_s, cap_s };
                }
            }
        }
    }
    for stage in drape_bench::world::carry_and_hand_over(&garment, hold, &params)? {
        let nodes: Vec<String> = stage
            .nodes
            .iter()
            .map(|p| format!("[{:.6},{:.6},{:.6}]", p.x, p.y, p.z))
            .collect();
        println!(
            "{{\"stage\":\"{}\",\"wall_s\":{:.3},\"settled_s\":{:.3},\"factorizations\":{},\"nodes\":[{}]}}",
            stage.name,
            stage.wall_s,
            stage.settled_s,
            stage.factorizations,
            nodes.join(",")
        );
    }
    Ok(())
}
