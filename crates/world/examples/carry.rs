//! The cell's three costly motions on one hold, timed, with the garment's
//! 20 nodes after each (for the drift study of `docs/figures.md`):
//! `cargo run --release -p drape-world --example carry -- HOLD [stiff|soft] [shift_mm]`.
//!
//! 1. `hold`: the first gripper lifts the default pullover at HOLD and the
//!    garment settles ([`World::hold`]);
//! 2. `carry`: that gripper carries it 0.7 m along world +X and it settles
//!    ([`World::move_gripper`]);
//! 3. `hand_over`: the second gripper closes on the lowest vertex, the jaws
//!    along its normal, lifts it 0.5 m, and the first lets go
//!    ([`World::grasp_with`], [`World::move_gripper`], [`World::release`]):
//!    the garment hangs from the second gripper.
//!
//! `shift_mm` moves the hold point by that much along the layout's u axis:
//! the path's own spread when its start is moved (the cell's chaos). One
//! JSON line per stage on stdout: the stage, its wall seconds, the settle's
//! steps, and the nodes `[x, y, z]` in metres.

use drape_garment::{GarmentModel, GarmentSpec, HoldSpec, Material, Style};
use drape_geom::{Pose, Rotation, Vector3};
use drape_physics::cloth::SettleReport;
use drape_world::{Hand, World, WorldParams};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let hold: HoldSpec = args.first().map_or("node:10", String::as_str).parse()?;
    let mut spec = GarmentSpec::with_defaults(Style::Pullover);
    spec.material = Material::preset(args.get(1).map_or("stiff", String::as_str))?;
    let shift_m: f64 = args.get(2).map_or(Ok(0.0), |s| s.parse::<f64>())? * 1e-3;
    let garment = GarmentModel::build(&spec)?;
    let hold = if shift_m != 0.0 {
        let uv = hold.layout_point(&garment)?;
        format!("uv:{},{}", uv.x + shift_m, uv.y).parse()?
    } else {
        hold
    };
    let mut world = World::new(garment, &WorldParams::default())?;
    let start = std::time::Instant::now();
    let report = world.hold(hold)?;
    print_stage(&world, "hold", start, &[report.settle]);

    let start = std::time::Instant::now();
    let grip = world.first.as_ref().ok_or("nothing held")?.world_from_grip;
    let to = Pose::from_parts(
        (grip.translation.vector + Vector3::new(0.7, 0.0, 0.0)).into(),
        grip.rotation,
    );
    let carried = world.move_gripper(Hand::First, &to)?;
    print_stage(&world, "carry", start, &[carried]);

    let start = std::time::Instant::now();
    let (v, _) =
        world.sim.x.iter().enumerate().fold(
            (0, f64::MAX),
            |a, (i, p)| if p.z < a.1 { (i, p.z) } else { a },
        );
    let normals = drape_world::render::vertex_normals(&world.sim.x, &world.mesh.triangles);
    let y = normals[v];
    let z = -Vector3::z().cross(&y).cross(&y).normalize();
    let at = Pose::from_parts(
        world.sim.x[v].coords.into(),
        Rotation::from_basis_unchecked(&[y.cross(&z), y, z]),
    );
    let grasp = world.grasp_with(Hand::Second, &at)?;
    if !grasp.succeeded {
        return Err("the hand-over grasp caught nothing".into());
    }
    let up = Pose::from_parts(
        (at.translation.vector + Vector3::new(0.0, 0.0, 0.5)).into(),
        at.rotation,
    );
    let lifted = world.move_gripper(Hand::Second, &up)?;
    let released = world.release(Hand::First)?;
    print_stage(&world, "hand_over", start, &[lifted, released]);
    Ok(())
}

fn print_stage(world: &World, stage: &str, start: std::time::Instant, settles: &[SettleReport]) {
    let nodes: Vec<String> = (0..world.garment.nodes.len())
        .map(|k| {
            let p = world.node_position(k);
            format!("[{:.6},{:.6},{:.6}]", p.x, p.y, p.z)
        })
        .collect();
    let steps: Vec<String> = settles
        .iter()
        .map(|s| format!("{{\"steps\":{},\"settled\":{}}}", s.steps, s.settled))
        .collect();
    println!(
        "{{\"stage\":\"{stage}\",\"wall_s\":{:.3},\"settles\":[{}],\"nodes\":[{}]}}",
        start.elapsed().as_secs_f64(),
        steps.join(","),
        nodes.join(",")
    );
}
