//! `drape garment --style S [--pattern P.json] [--size NAME=METRES ...] --out G.json`.

use std::path::PathBuf;

use anyhow::{Context, Result, anyhow, bail};
use drape_garment::{GarmentModel, GarmentSpec, Material, Sizes, Style};

/// Sizes per style, for `--help`.
const SIZES_HELP: &str = "Sizes (metres; missing ones take these defaults):
  pullover, tshirt: trunk_width_m trunk_length_m sleeve_length_m sleeve_width_m neck_width_m
  trousers: waist_width_m length_m inseam_m leg_width_m
  towel: width_m length_m";

/// Arguments of `drape garment`.
#[derive(clap::Args)]
#[command(after_help = SIZES_HELP)]
pub struct Args {
    /// The style: pullover, tshirt, trousers or towel.
    #[arg(long)]
    style: String,
    /// A size, NAME=METRES (repeatable), e.g. trunk_width_m=0.5; it
    /// overrides the pattern's.
    #[arg(long = "size", value_name = "NAME=METRES")]
    sizes: Vec<String>,
    /// A sewing pattern (GarmentCode's `*_specification.json`) whose
    /// garment's sizes, measured laid flat, replace the defaults.
    #[arg(long, value_name = "P.json")]
    pattern: Option<PathBuf>,
    /// The material: stiff, soft, tshirt-knit, sweater-knit or
    /// trousers-woven.
    #[arg(long, default_value = "stiff")]
    material: String,
    /// The garment file to write.
    #[arg(long)]
    out: PathBuf,
}

/// Writes the garment file with every size filled in.
pub fn run(args: Args) -> Result<String> {
    let style: Style = args.style.parse()?;
    let given = args
        .sizes
        .iter()
        .map(|s| {
            let (name, value) = s
                .split_once('=')
                .ok_or_else(|| anyhow!("--size {s:?} is not NAME=METRES"))?;
            let metres: f64 = value
                .trim()
                .parse()
                .with_context(|| format!("--size {name}: {value:?} is not a number"))?;
            Ok((name.trim().to_string(), metres))
        })
        .collect::<Result<Vec<_>>>()?;
    // The later of two values would win silently: a size meant for another
    // name, or an edit that added a value instead of changing it.
    for (k, (name, metres)) in given.iter().enumerate() {
        if let Some((_, first)) = given[..k].iter().find(|(n, _)| n == name) {
            bail!("--size {name} is given twice ({first} and {metres}); give each size once");
        }
    }
    let (measured, from) = match &args.pattern {
        None => (Vec::new(), String::new()),
        Some(path) => {
            let pattern = drape_io::pattern::read_pattern(path)?;
            let measured = pattern
                .measurements(style)
                .with_context(|| format!("{}", path.display()))?;
            let ease = (0..pattern.stitches.len())
                .map(|s| pattern.ease(s))
                .fold(0.0, f64::max);
            let from = format!(
                " from {} ({} panels, {} seams, ease up to {:.1} %)",
                path.display(),
                pattern.panels.len(),
                pattern.stitches.len(),
                100.0 * ease
            );
            (measured, from)
        }
    };
    let sizes: Vec<(String, f64)> = measured
        .into_iter()
        .filter(|(name, _)| given.iter().all(|(n, _)| n != name))
        .chain(given.iter().cloned())
        .collect();
    let spec = GarmentSpec {
        style,
        sizes: Sizes::new(style, &sizes).map_err(|e| match &args.pattern {
            Some(path) => anyhow!("{}: the pattern's measured sizes: {e}", path.display()),
            None => e.into(),
        })?,
        material: Material::preset(&args.material)?,
    };
    let model = GarmentModel::build(&spec)?;
    drape_io::garment::write_garment(&args.out, &spec)?;
    Ok(format!(
        "garment: {style}{from}, {} nodes, {} springs, {:.3} kg (wrote {})",
        model.nodes.len(),
        model.springs.len(),
        model.mass_kg(),
        args.out.display()
    ))
}
