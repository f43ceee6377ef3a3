//! The benchmark protocols of `BENCHMARKS.md`. Each protocol writes
//! `DIR/bench.json` (`drape.bench/1`: the machine, the commit and the figures)
//! and `DIR/report.md`.
//!
//! Timings are medians over repeated runs with their spread; comparisons with
//! a peer are ratios measured in the same run.

use std::path::Path;
use std::time::Instant;

use drape_geom::Real;
use serde::Serialize;
use serde_json::Value;

mod camera;
pub mod episodes;
mod estimate;
mod grasp;
mod hang;
mod paper;
pub use paper::{ceiling_set, pullover_holds};
mod prediction;
mod python;
mod reproducibility;
mod speed;
mod verify;
pub mod world;

/// Errors of a benchmark run.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// Writing the output failed.
    #[error("cannot write {path}: {source}")]
    Write {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// A stage failed.
    #[error("benchmark stage {stage} failed: {reason}")]
    Stage {
        /// The stage name.
        stage: String,
        /// Why.
        reason: String,
    },
}

/// A benchmark protocol.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Protocol {
    /// The cost of each stage.
    Speed,
    /// The world's physics against peer simulators (`hang`).
    Hang,
    /// Section VII.A: state estimation on world scenes (`paper`).
    Paper,
    /// Section V on the same scenes, executed in the cell (`grasp`).
    Grasp,
    /// The closed loop to both shoulders (`episodes`).
    Episodes,
    /// The verdicts on grasps and spreads the cell places (`verify`).
    Verify,
    /// How far apart two garments of one make hang, per build
    /// (`reproducibility`).
    Reproducibility,
}

impl std::str::FromStr for Protocol {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "speed" => Ok(Protocol::Speed),
            "hang" => Ok(Protocol::Hang),
            "paper" => Ok(Protocol::Paper),
            "grasp" => Ok(Protocol::Grasp),
            "episodes" => Ok(Protocol::Episodes),
            "verify" => Ok(Protocol::Verify),
            "reproducibility" => Ok(Protocol::Reproducibility),
            other => Err(format!(
                "unknown protocol {other:?}; expected one of: speed, hang, paper, grasp, episodes, verify, reproducibility"
            )),
        }
    }
}

impl Protocol {
    /// The key of this protocol in `bench.json`.
    pub fn name(self) -> &'static str {
        match self {
            Protocol::Speed => "speed",
            Protocol::Hang => "hang",
            Protocol::Paper => "paper",
            Protocol::Grasp => "grasp",
            Protocol::Episodes => "episodes",
            Protocol::Verify => "verify",
            Protocol::Reproducibility => "reproducibility",
        }
    }
}

/// Wall-time statistics of one stage, in the `bench.json` form.
#[derive(Clone, Debug, Serialize)]
pub struct Timing {
    /// Median wall time, seconds.
    pub median_s: f64,
    /// Fastest run, seconds.
    pub min_s: f64,
    /// Slowest run, seconds.
    pub max_s: f64,
    /// Number of runs.
    pub runs: usize,
}

impl Timing {
    /// The statistics of measured wall times, seconds (at least one).
    pub fn from_samples(mut seconds: Vec<f64>) -> Timing {
        assert!(!seconds.is_empty(), "a timing needs a sample");
        seconds.sort_by(f64::total_cmp);
        Timing {
            median_s: seconds[seconds.len() / 2],
            min_s: seconds[0],
            max_s: seconds[seconds.len() - 1],
            runs: seconds.len(),
        }
    }
}

/// A share's 95 % interval (Wilson's), percent.
pub(crate) fn wilson(k: usize, n: usize) -> [Real; 2] {
    if n == 0 {
        return [Real::NAN; 2];
    }
    let (z, n_f, p) = (1.96, n as Real, k as Real / n as Real);
    let centre = (p + z * z / (2.0 * n_f)) / (1.0 + z * z / n_f);
    let half = z * (p * (1.0 - p) / n_f + z * z / (4.0 * n_f * n_f)).sqrt() / (1.0 + z * z / n_f);
    [
        100.0 * (centre - half).max(0.0),
        100.0 * (centre + half).min(1.0),
    ]
}

/// Runs `f` `runs` times (after one warm-up) and returns the statistics.
pub fn time_runs<T>(runs: usize, mut f: impl FnMut() -> T) -> Timing {
    std::hint::black_box(f());
    let seconds: Vec<f64> = (0..runs.max(1))
        .map(|_| {
            let start = Instant::now();
            std::hint::black_box(f());
            start.elapsed().as_secs_f64()
        })
        .collect();
    Timing::from_samples(seconds)
}

/// A protocol's result: the figures for `bench.json` and the Markdown report.
pub struct Outcome {
    /// The value stored under the protocol's key in `bench.json`.
    pub figures: Value,
    /// The body of `report.md`.
    pub report_md: String,
    /// One line for the terminal.
    pub summary: String,
}

/// Options of a benchmark run beyond its output folder.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// `paper`: a folder of world scenes (`<material>/<hold>/`, as `drape
    /// scene` writes them). A scene found there is read instead of
    /// simulated; one missing is simulated and saved there. Rerunning the
    /// estimate on the same scenes takes seconds instead of minutes.
    pub scenes: Option<std::path::PathBuf>,
    /// `paper`: also measure the estimator's ceiling, with the cloth's own
    /// shapes from twin garments (true sizes off by a few percent) as its
    /// prediction set (see the `paper` module docs). About doubles the run.
    pub ceiling: bool,
    /// `paper`: how the cell's garment is made (its scenes are kept under
    /// `sewn/` of the scenes folder for [`drape_world::Build::Sewn`]).
    pub build: drape_world::Build,
    /// `paper`: lay the garment ruffled on the table before each hold
    /// (`drape scene --ruffle`, seeded by the scene's seed), so that the
    /// garment hangs in shapes no parameter was tuned on: a held-out run.
    pub ruffled: bool,
    /// `grasp`: only the first this many holds of each material; `verify`:
    /// of its first holds; `reproducibility`: holds sampled of each kind;
    /// `episodes`: this many seeds per material and set of first holds
    /// (default 50).
    pub holds: Option<usize>,
    /// `episodes`: episodes run at once (default one per core).
    pub threads: Option<usize>,
    /// `episodes`: the prediction model of the vision module; `paper` and
    /// `episodes`: its shapes per hold.
    pub predictor: drape_predict::Predictor,
}

/// Runs `protocol` and writes `out/bench.json` and `out/report.md`.
pub fn run(protocol: Protocol, out: &Path, options: &Options) -> Result<String, BenchError> {
    // The commit the binary was built from (build.rs), not the checkout's.
    let commit = env!("DRAPE_COMMIT");
    let outcome = match protocol {
        Protocol::Speed => speed::run(out)?,
        Protocol::Hang => hang::run(out)?,
        Protocol::Paper => paper::run(out, options)?,
        Protocol::Grasp => grasp::run(out, options.holds)?,
        Protocol::Verify => verify::run(options.holds)?,
        Protocol::Reproducibility => reproducibility::run(options.holds)?,
        Protocol::Episodes => {
            let defaults = episodes::EpisodesConfig::default();
            let config = episodes::EpisodesConfig {
                seeds: options.holds.unwrap_or(defaults.seeds),
                predictor: options.predictor,
                threads: options.threads.unwrap_or(defaults.threads),
                ..defaults
            };
            episodes::run(out, &config)?
        }
    };
    let machine = machine_description();
    let bench_file = out.join("bench.json");
    let figures = outcome.figures;
    drape_io::bench::write_bench(&bench_file, &machine, commit, protocol.name(), figures).map_err(
        |source| BenchError::Write {
            path: bench_file.display().to_string(),
            source,
        },
    )?;
    let report = format!(
        "# drape bench {}\n\nMachine: {machine}  \nCommit: {commit}\n\n{}",
        protocol.name(),
        outcome.report_md
    );
    write(out, "report.md", &report)?;
    Ok(format!(
        "{} (wrote {}/bench.json)",
        outcome.summary,
        out.display()
    ))
}

fn write(dir: &Path, name: &str, text: &str) -> Result<(), BenchError> {
    let path = dir.join(name);
    std::fs::create_dir_all(dir)
        .and_then(|_| std::fs::write(&path, text))
        .map_err(|source| BenchError::Write {
            path: path.display().to_string(),
            source,
        })
}

/// CPU model and core count, as far as the OS tells.
pub fn machine_description() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    format!("{cpu}, {cores} cores, {}", std::env::consts::OS)
}
