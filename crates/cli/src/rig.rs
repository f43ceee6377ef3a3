//! `drape rig check|convert|triangulate|project`: calibration tools.
//!
//! `RIG` is any format `drape_io::rig::read_rig` recognises: a
//! `drape.rig/1` file, an OpenCV YAML, `intrinsics.yml,extrinsics.yml`,
//! `left.yaml,right.yaml` (ROS camera_info), or a cloth-competition
//! observation folder.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use drape_geom::{Point2, Real};
use drape_io::file_error::write_json;
use drape_io::rig::{LoadedRig, RigReadOptions, read_rig, write_rig};
use drape_io::rig_points;

/// Arguments of `drape rig`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: RigCommand,
}

#[derive(clap::Subcommand)]
enum RigCommand {
    /// Print the baseline, focal lengths, fields of view, whether the pair is
    /// rectified, and anything suspicious.
    Check {
        /// The rig (file, `a.yml,b.yml` pair, or folder).
        rig: String,
        #[command(flatten)]
        source: SourceArgs,
        /// Also write the report as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// Convert a rig to drape.rig/1 (or another format with --to).
    Convert {
        /// The rig (file, `a.yml,b.yml` pair, or folder).
        rig: String,
        #[command(flatten)]
        source: SourceArgs,
        /// Output: a file; `left.yaml,right.yaml` for --to ros; a folder for
        /// --to cloth-competition.
        #[arg(long)]
        out: String,
        /// Output format.
        #[arg(long, value_enum, default_value_t = Target::Drape)]
        to: Target,
    },
    /// Triangulate pixel pairs: reads {"pairs": [{"left": [u, v], "right": [u, v]}, ...]}.
    Triangulate {
        /// The rig.
        #[arg(long)]
        rig: String,
        #[command(flatten)]
        source: SourceArgs,
        /// The pixel pairs (as in the images, distorted).
        #[arg(long)]
        pairs: PathBuf,
        /// Where to write the drape.points/1 file.
        #[arg(long, default_value = "points.json")]
        out: PathBuf,
    },
    /// Project points (drape.points/1: their `xyz`; a key drape does not write is refused) into both images.
    Project {
        /// The rig.
        #[arg(long)]
        rig: String,
        #[command(flatten)]
        source: SourceArgs,
        /// The points, in the rig's world.
        #[arg(long)]
        points: PathBuf,
        /// Where to write the pairs file (`null` where a camera does not see a point).
        #[arg(long, default_value = "pairs.json")]
        out: PathBuf,
    },
}

/// Output formats of `drape rig convert`.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
enum Target {
    /// drape.rig/1 JSON.
    Drape,
    /// OpenCV FileStorage YAML (M1 D1 M2 D2 R T, metres).
    Opencv,
    /// Two ROS camera_info files (rectified rigs only).
    Ros,
    /// A cloth-competition observation folder's calibration files.
    ClothCompetition,
}

/// What a calibration file may leave out.
#[derive(clap::Args)]
struct SourceArgs {
    /// Image size WxH, for files that omit it (OpenCV's often do).
    #[arg(long, value_name = "WxH")]
    image_size: Option<String>,
    /// An image from the camera, to take the image size from.
    #[arg(long, conflicts_with = "image_size")]
    image: Option<PathBuf>,
    /// Unit of OpenCV's T: m, cm, mm, or metres per unit as a number.
    #[arg(long, default_value = "m")]
    t_unit: String,
    /// ROS camera_info: describe the rectified images instead of the raw ones.
    #[arg(long)]
    rectified: bool,
}

impl SourceArgs {
    fn options(&self) -> Result<RigReadOptions> {
        let image_size = match (&self.image_size, &self.image) {
            (Some(s), _) => Some(parse_size(s)?),
            (None, Some(path)) => Some(
                image::image_dimensions(path)
                    .with_context(|| format!("cannot read the image size of {}", path.display()))?,
            ),
            (None, None) => None,
        };
        let translation_unit_m = match self.t_unit.as_str() {
            "m" => 1.0,
            "cm" => 0.01,
            "mm" => 0.001,
            other => other
                .parse::<Real>()
                .ok()
                .filter(|u| u.is_finite() && *u > 0.0)
                .with_context(|| {
                    format!("--t-unit {other:?}: expected m, cm, mm or a positive number of metres")
                })?,
        };
        Ok(RigReadOptions {
            image_size,
            translation_unit_m,
            rectified_images: self.rectified,
        })
    }

    fn load(&self, rig: &str) -> Result<LoadedRig> {
        Ok(read_rig(rig, &self.options()?)?)
    }
}

fn parse_size(s: &str) -> Result<(u32, u32)> {
    let parsed = s
        .split_once(['x', 'X'])
        .and_then(|(w, h)| Some((w.trim().parse().ok()?, h.trim().parse().ok()?)));
    match parsed {
        Some((w, h)) if w > 0 && h > 0 => Ok((w, h)),
        _ => bail!("--image-size {s:?}: expected WIDTHxHEIGHT in pixels, e.g. 640x480"),
    }
}

/// Runs `drape rig ...`.
pub fn run(args: Args) -> Result<String> {
    match args.command {
        RigCommand::Check { rig, source, json } => check(&rig, &source, json),
        RigCommand::Convert {
            rig,
            source,
            out,
            to,
        } => convert(&rig, &source, &out, to),
        RigCommand::Triangulate {
            rig,
            source,
            pairs,
            out,
        } => triangulate(&rig, &source, &pairs, &out),
        RigCommand::Project {
            rig,
            source,
            points,
            out,
        } => project(&rig, &source, &points, &out),
    }
}

fn check(spec: &str, source: &SourceArgs, json_out: Option<PathBuf>) -> Result<String> {
    let loaded = source.load(spec)?;
    let report = loaded.rig.report();
    let [fl, fr] = report.focal_lengths_px;
    let [vl, vr] = report.fields_of_view_deg;
    let (wl, hl) = loaded.rig.left().image_size();
    let (wr, hr) = loaded.rig.right().image_size();
    let mut lines = vec![format!(
        "{spec}: {} rig, baseline {:.4} m, {}, {} warning(s)",
        loaded.format.name(),
        report.baseline_m,
        if report.rectified {
            "rectified"
        } else {
            "not rectified"
        },
        report.warnings.len()
    )];
    lines.push(format!(
        "  left:  {wl}x{hl} px, fx {:.2} fy {:.2} px, field of view {:.1}° x {:.1}°",
        fl[0], fl[1], vl[0], vl[1]
    ));
    lines.push(format!(
        "  right: {wr}x{hr} px, fx {:.2} fy {:.2} px, field of view {:.1}° x {:.1}°",
        fr[0], fr[1], vr[0], vr[1]
    ));
    lines.push(format!(
        "  rotation between the cameras: {:.3}°",
        report.rotation_between_deg
    ));
    lines.push(format!(
        "  world pose: {}",
        if loaded.world_pose_given {
            "given"
        } else {
            "none (the world is the left camera's frame)"
        }
    ));
    lines.extend(
        report
            .rectification_issues
            .iter()
            .map(|i| format!("  not rectified: {i}")),
    );
    lines.extend(loaded.notes.iter().map(|n| format!("  note: {n}")));
    lines.extend(report.warnings.iter().map(|w| format!("  warning: {w}")));
    if let Some(path) = json_out {
        write_json(
            &path,
            &drape_io::rig::rig_check_value(spec, &loaded, &report),
        )?;
    }
    Ok(lines.join("\n"))
}

fn convert(spec: &str, source: &SourceArgs, out: &str, to: Target) -> Result<String> {
    let loaded = source.load(spec)?;
    let rig = &loaded.rig;
    match to {
        Target::Drape => write_rig(out, rig, loaded.world_pose_given)?,
        Target::Opencv => drape_io::opencv::write_opencv_yaml(out, rig, 1.0)?,
        Target::Ros => {
            let (l, r) = match out.split(',').collect::<Vec<_>>()[..] {
                [l, r] if !l.is_empty() && !r.is_empty() => (l, r),
                _ => bail!("--to ros writes two files: give --out left.yaml,right.yaml"),
            };
            if std::path::Path::new(l) == std::path::Path::new(r) {
                bail!("--out {out}: the left and right camera_info files must differ");
            }
            drape_io::ros::write_camera_infos(l, r, rig)?;
        }
        Target::ClothCompetition => drape_io::cloth_competition::write_rig_dir(out, rig)?,
    }
    Ok(format!(
        "converted {spec} ({}) to {out} ({to:?}), baseline {:.4} m",
        loaded.format.name(),
        rig.baseline_m()
    ))
}

fn triangulate(spec: &str, source: &SourceArgs, pairs_file: &Path, out: &Path) -> Result<String> {
    let loaded = source.load(spec)?;
    let pairs = rig_points::read_pairs(pairs_file)?;
    rig_points::check_pairs_in_images(pairs_file, &pairs, &loaded.rig)?;
    let triangulations: Vec<_> = pairs
        .iter()
        .map(|pair| match pair {
            [Some(l), Some(r)] => loaded.rig.triangulate(l, r),
            _ => None,
        })
        .collect();
    write_json(
        out,
        &rig_points::points_to_value(&triangulations, !loaded.world_pose_given),
    )?;
    let mut errors: Vec<Real> = triangulations
        .iter()
        .flatten()
        .map(|t| t.reprojection_error_px[0].max(t.reprojection_error_px[1]))
        .collect();
    errors.sort_by(Real::total_cmp);
    let median = errors
        .get(errors.len() / 2)
        .map_or("none".into(), |e| format!("{e:.3} px"));
    Ok(format!(
        "triangulated {} of {} pairs (median worst-image reprojection error {median}); wrote {}",
        errors.len(),
        pairs.len(),
        out.display()
    ))
}

fn project(spec: &str, source: &SourceArgs, points: &Path, out: &Path) -> Result<String> {
    let loaded = source.load(spec)?;
    let points = rig_points::read_points_for_rig(points, loaded.world_pose_given)?;
    let pairs: Vec<[Option<Point2>; 2]> = points
        .iter()
        .map(|p| p.map_or([None, None], |p| loaded.rig.project_in_images(&p)))
        .collect();
    let seen_by_both = pairs
        .iter()
        .filter(|[l, r]| l.is_some() && r.is_some())
        .count();
    write_json(out, &rig_points::pairs_to_value(&pairs))?;
    Ok(format!(
        "projected {} points, {seen_by_both} seen by both cameras; wrote {}",
        points.len(),
        out.display()
    ))
}
