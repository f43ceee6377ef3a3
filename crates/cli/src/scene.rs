//! `drape scene --garment G.json --hold SPEC --out DIR [--material stiff|soft]
//! [--seed N] [--size WxH] [--background plain|textured|cluttered] [--edge M]
//! [--turn DEG ...] [--ruffle SEED] [--build sheet|sewn]`.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use drape_garment::{HoldSpec, Material};
use drape_world::render::Background;
use drape_world::scene::{SceneParams, look_seed, make_scene, turned_look};
use drape_world::{Build, Panel, RUFFLE_AMPLITUDE_M, Ruffle};

/// Arguments of `drape scene`.
#[derive(clap::Args)]
pub struct Args {
    /// The garment file (style and true sizes).
    #[arg(long)]
    garment: PathBuf,
    /// Where the first gripper holds: node:N, mid:N-M or uv:U,V.
    #[arg(long)]
    hold: HoldSpec,
    /// Folder for the scene files.
    #[arg(long)]
    out: PathBuf,
    /// Material preset, overriding the garment file's: stiff, soft, or a
    /// measured fabric (tshirt-knit, sweater-knit, trousers-woven; meant
    /// for --build sewn).
    #[arg(long)]
    material: Option<String>,
    /// Seed of the sensor noise, background and size perturbation.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    seed: u64,
    /// Image size, WIDTHxHEIGHT (same field of view at any size).
    #[arg(long, default_value = "640x480")]
    size: String,
    /// Background: plain, textured or cluttered.
    #[arg(long, default_value = "plain")]
    background: Background,
    /// Dense mesh edge, metres (default 0.015, lifted at 0.025; 0.025 takes about half the time).
    #[arg(long, allow_negative_numbers = true)]
    edge: Option<f64>,
    /// A further look: the stereo pair after the first gripper turns the
    /// garment by DEG degrees about the vertical (counter-clockwise seen
    /// from above), written to OUT/look_2, OUT/look_3, … in the order given.
    #[arg(long, allow_negative_numbers = true)]
    turn: Vec<f64>,
    /// Lay the garment on the table in smooth bumps up to 2 cm high drawn
    /// from SEED, instead of flat, before the hold: the same hold then
    /// hangs in another shape, as a garment picked up twice does (for a
    /// held-out set).
    #[arg(long, allow_negative_numbers = true)]
    ruffle: Option<u64>,
    /// How the garment is made: one sheet cut to its outline, or a front
    /// and a back sewn at the sides, shoulders and sleeves (open at the
    /// hem, cuffs and neck; meshed at 0.025 or --edge if coarser, about ten
    /// times the sheet's time).
    #[arg(long, default_value = "sheet")]
    build: Build,
    /// Seconds the simulation may take before it is stopped with an error
    /// (the default pullover takes about 10; a garment near the 3 m limit
    /// at the default edge, many minutes).
    #[arg(long, default_value_t = 600.0, allow_negative_numbers = true)]
    max_seconds: f64,
}

/// How often a long simulation says it is still running, seconds.
const PROGRESS_EVERY_S: u64 = 15;

/// [`make_scene`] on a thread of its own, saying every
/// [`PROGRESS_EVERY_S`] seconds that it is still running (minutes of
/// silence look like a hang).
fn make_scene_with_progress(
    spec: &drape_garment::GarmentSpec,
    hold: HoldSpec,
    params: &SceneParams,
    seed: u64,
) -> Result<drape_world::scene::Scene> {
    let start = std::time::Instant::now();
    std::thread::scope(|scope| {
        let (done, wait) = std::sync::mpsc::channel();
        scope.spawn(move || {
            // The receiver outlives the thread; a failed send cannot happen.
            let _ = done.send(make_scene(spec, hold, params, seed));
        });
        let every = std::time::Duration::from_secs(PROGRESS_EVERY_S);
        loop {
            match wait.recv_timeout(every) {
                Ok(scene) => return Ok(scene?),
                Err(std::sync::mpsc::RecvTimeoutError::Timeout) => eprintln!(
                    "drape: scene: still simulating ({:.0} s of at most {:.0} s)",
                    start.elapsed().as_secs_f64(),
                    params.world.time_budget_s
                ),
                Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                    bail!("scene: the simulation stopped without a result")
                }
            }
        }
    })
}

fn parse_size(text: &str) -> Result<(u32, u32)> {
    let (w, h) = text
        .split_once('x')
        .with_context(|| format!("--size {text:?} is not WIDTHxHEIGHT"))?;
    let (w, h): (u32, u32) = (
        w.parse().with_context(|| format!("--size width {w:?}"))?,
        h.parse().with_context(|| format!("--size height {h:?}"))?,
    );
    if !(16..=8192).contains(&w) || !(16..=8192).contains(&h) {
        bail!("--size {text}: width and height must be 16..8192 pixels");
    }
    Ok((w, h))
}

/// Holds the garment, renders both views and writes the scene folder.
pub fn run(args: Args) -> Result<String> {
    if let Some(bad) = args.turn.iter().find(|t| !t.is_finite() || t.abs() > 360.0) {
        bail!("--turn {bad}: give a turn in degrees, -360 to 360");
    }
    let mut spec = drape_io::garment::read_garment(&args.garment)?;
    if let Some(name) = &args.material {
        spec.material = Material::preset(name)?;
    }
    let (width, height) = parse_size(&args.size)?;
    let mut params = SceneParams::default();
    params.rig = params.rig.with_image_size(width, height);
    params.render.background = args.background;
    if let Some(edge) = args.edge {
        params.world.edge_m = edge;
    }
    params.world.build = args.build;
    params.world.ruffle = args.ruffle.map(|seed| Ruffle {
        amplitude_m: RUFFLE_AMPLITUDE_M,
        seed,
    });
    if !(args.max_seconds.is_finite() && args.max_seconds > 0.0) {
        bail!(
            "--max-seconds {}: give a positive number of seconds",
            args.max_seconds
        );
    }
    params.world.time_budget_s = args.max_seconds;
    crate::output::check_output_folder("--out", &args.out)?;
    let start = std::time::Instant::now();
    let scene = make_scene_with_progress(&spec, args.hold, &params, args.seed)?;
    if scene.truth.touches_table {
        // The shape is not a hanging one; said, and recorded in truth.json.
        eprintln!(
            "drape: warning: the garment touches the table (its lowest point {:.3} m above it): it is too long to hang free from this hold",
            scene.truth.lowest_above_table_m.max(0.0)
        );
    }
    let seconds = start.elapsed().as_secs_f64();
    // Written whole: looks, an estimate or a grasp of an earlier scene in
    // this folder would be read as this one's, so they go.
    let stage = crate::output::Staged::begin("--out", &args.out)?;
    drape_scenes::write_scene(&scene, stage.path())?;
    for (k, turn) in args.turn.iter().enumerate() {
        let number = k + 2;
        let seed = look_seed(args.seed, number);
        let look = turned_look(&scene, &params.render, turn.to_radians(), seed);
        drape_scenes::write_look(&look, stage.path(), number)?;
    }
    stage.commit(crate::output::scene_file)?;
    let settle = &scene.hold.settle;
    Ok(format!(
        "scene {} ({}) held at {}{} (nearest node {}, {}), {} vertices, settled {} (speed {:.4} m/s, residual {:.2} weights){} in {seconds:.2} s, {} look(s) -> {}",
        spec.style.name(),
        scene.truth.build,
        args.hold,
        args.ruffle.map_or(String::new(), |seed| format!(
            " after lying ruffled (seed {seed})"
        )),
        scene.truth.held.nearest_node,
        held_layers(&scene.truth.held.layers),
        scene.world.sim.x.len(),
        settle.settled,
        settle.max_speed_m_s,
        settle.max_residual,
        if scene.truth.touches_table {
            ", lying on the table"
        } else {
            ""
        },
        1 + args.turn.len(),
        args.out.display()
    ))
}

/// "front layer" or "front and back layers": what the jaws hold.
fn held_layers(layers: &[Panel]) -> String {
    let names: Vec<&str> = layers.iter().map(|p| p.name()).collect();
    match names.len() {
        1 => format!("{} layer", names[0]),
        _ => format!("{} layers", names.join(" and ")),
    }
}
