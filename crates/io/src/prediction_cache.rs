//! The prediction set, computed once per garment and cached on disk.
//!
//! A prediction set depends only on the garment file (style, sizes,
//! material), so it is stored under a key derived from the garment's
//! canonical JSON: the `drape.garment/1` value of [`garment_to_value`] with
//! every size written out, object keys sorted, no whitespace, numbers as
//! `serde_json` prints them (shortest round-trip form), followed by the
//! model version ([`drape_predict::MODEL_VERSION`]): a set predicted by an
//! earlier spring model is never reused. The key is the 64-bit FNV-1a hash
//! of those bytes in hexadecimal; the file is `prediction-<key>.json`
//! (`drape.prediction/1`) in the cache folder. FNV-1a is not cryptographic,
//! and needs not be: a cached file is used only when the garment it records
//! equals the one asked for, so a collision costs a recomputation, never a
//! wrong answer.
//!
//! The cache folder is `$DRAPE_CACHE`, else `$XDG_CACHE_HOME/drape`, else
//! `$HOME/.cache/drape` ([`cache_dir_from_env`]); with none of them the set
//! is computed and not stored. A cached file is written to a temporary name
//! and renamed, so two runs racing on the same garment never read half a
//! file. Cached sets hold every node and every adjacent-node midpoint
//! ([`Holds::NodesAndMidpoints`]), so one file serves both of Section IV's
//! procedures.
//!
//! Two models predict the hanging shapes ([`PredictionModel`]): the paper's
//! spring model, and the cloth model ([`drape_predict::cloth_model`]),
//! whose cloth simulation the caller hands in ([`ClothSimulation`]; the
//! cell's, `drape_world::hanging_shapes_at`). A missing set is computed by
//! the model asked for, in `drape_predict`; this module only finds, reads and
//! writes the files. The cloth model's sets are keyed apart (its name,
//! [`CLOTH_MODEL_VARIANTS`] and [`CLOTH_MODEL_VERSION`] join the key), and
//! the number of shapes tried per hold ([`Predictor::shapes`]) joins every
//! key, and the spring model's knobs ([`Predictor::hang`]) join its key when
//! they are not the defaults (fitted to the garment, say).

use std::path::{Path, PathBuf};

use drape_estimate::EstimateError;
use drape_garment::GarmentSpec;
use drape_physics::spring_model::HangParams;
use drape_predict::cloth_model::{CLOTH_MODEL_VARIANTS, CLOTH_MODEL_VERSION};
use drape_predict::{
    ClothSimulation, Holds, MODEL_VERSION, PredictError, PredictionModel, PredictionSet, Predictor,
};
use serde_json::Value;

use crate::file_error::FileError;
use crate::garment::garment_to_value;
use crate::prediction::{read_prediction, write_prediction};

/// Why no prediction set could be had.
#[derive(Debug, thiserror::Error)]
pub enum PredictionCacheError {
    /// A prediction file given explicitly cannot be read.
    #[error(transparent)]
    File(#[from] FileError),
    /// A prediction file given explicitly is for another style of garment.
    #[error("{path}: {mismatch}")]
    Style {
        /// The prediction file.
        path: String,
        /// The mismatch ([`EstimateError::StyleMismatch`]).
        mismatch: EstimateError,
    },
    /// The prediction set cannot be computed.
    #[error("cannot compute the prediction set: {0}")]
    Predict(#[from] PredictError),
}

/// Where a prediction set came from.
#[derive(Clone, Debug, PartialEq)]
pub enum PredictionSource {
    /// A file the caller named.
    File {
        /// The file.
        path: PathBuf,
        /// Whether its garment differs from the one asked for in sizes or
        /// material (the style is the same).
        garment_differs: bool,
    },
    /// The cache held it.
    Cached(PathBuf),
    /// It was computed now.
    Computed {
        /// The cache file written, if any.
        written: Option<PathBuf>,
        /// Why the cache was not used or not written, if it was not.
        note: Option<String>,
    },
}

impl std::fmt::Display for PredictionSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PredictionSource::File {
                path,
                garment_differs,
            } => {
                write!(f, "prediction set from {}", path.display())?;
                if *garment_differs {
                    f.write_str(" (made for other sizes or material than the garment file)")?;
                }
                Ok(())
            }
            PredictionSource::Cached(path) => write!(f, "cached prediction set {}", path.display()),
            PredictionSource::Computed { written, note } => {
                f.write_str("prediction set computed")?;
                if let Some(path) = written {
                    write!(f, " and cached in {}", path.display())?;
                }
                if let Some(note) = note {
                    write!(f, " ({note})")?;
                }
                Ok(())
            }
        }
    }
}

/// The cache folder from environment variables, looked up through `var`
/// (pass `|k| std::env::var(k).ok()`): `DRAPE_CACHE`, else
/// `XDG_CACHE_HOME/drape`, else `HOME/.cache/drape`; empty values count as
/// unset.
pub fn cache_dir_from_env(var: impl Fn(&str) -> Option<String>) -> Option<PathBuf> {
    let get = |k: &str| var(k).filter(|s| !s.is_empty());
    get("DRAPE_CACHE")
        .map(PathBuf::from)
        .or_else(|| get("XDG_CACHE_HOME").map(|d| Path::new(&d).join("drape")))
        .or_else(|| get("HOME").map(|d| Path::new(&d).join(".cache").join("drape")))
}

/// The garment's canonical JSON (see the module docs).
pub fn canonical_garment_json(spec: &GarmentSpec) -> String {
    let mut out = String::new();
    write_canonical(&garment_to_value(spec), &mut out);
    out
}

fn write_canonical(value: &Value, out: &mut String) {
    match value {
        Value::Object(map) => {
            let mut keys: Vec<&String> = map.keys().collect();
            keys.sort();
            out.push('{');
            for (k, key) in keys.into_iter().enumerate() {
                if k > 0 {
                    out.push(',');
                }
                out.push_str(&Value::String(key.clone()).to_string());
                out.push(':');
                write_canonical(&map[key], out);
            }
            out.push('}');
        }
        Value::Array(items) => {
            out.push('[');
            for (k, item) in items.iter().enumerate() {
                if k > 0 {
                    out.push(',');
                }
                write_canonical(item, out);
            }
            out.push(']');
        }
        scalar => out.push_str(&scalar.to_string()),
    }
}

/// 64-bit FNV-1a.
fn fnv1a_64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |hash, &b| {
        (hash ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The cache key of a garment's set by `predictor`: 16 hexadecimal digits.
pub fn garment_key(spec: &GarmentSpec, predictor: Predictor) -> String {
    let shapes = format!(" shapes {}", predictor.shapes);
    match predictor.model {
        PredictionModel::Spring if predictor.hang != HangParams::default() => key_for(
            spec,
            MODEL_VERSION,
            &format!("{shapes} {:?}", predictor.hang),
        ),
        PredictionModel::Spring => key_for(spec, MODEL_VERSION, &shapes),
        PredictionModel::Cloth => key_for(
            spec,
            CLOTH_MODEL_VERSION,
            &format!(" cloth x{CLOTH_MODEL_VARIANTS}{shapes}"),
        ),
    }
}

fn key_for(spec: &GarmentSpec, model_version: u32, model_name: &str) -> String {
    let keyed = format!(
        "{}\nmodel{model_name} {model_version}",
        canonical_garment_json(spec)
    );
    format!("{:016x}", fnv1a_64(keyed.as_bytes()))
}

/// The cache file of a garment's set by `predictor` in `cache_dir`.
pub fn cache_path(
    cache_dir: impl AsRef<Path>,
    spec: &GarmentSpec,
    predictor: Predictor,
) -> PathBuf {
    cache_dir
        .as_ref()
        .join(format!("prediction-{}.json", garment_key(spec, predictor)))
}

/// The prediction set for `spec`: from `explicit` when given (refused if it
/// is for another style), else from the cache in `cache_dir`, else computed
/// by `predictor` (all nodes and midpoints, on every core; the cloth model
/// with the simulation `cloth`, which the spring model does not use) and
/// stored there.
pub fn load_prediction(
    spec: &GarmentSpec,
    predictor: Predictor,
    explicit: Option<&Path>,
    cache_dir: Option<&Path>,
    cloth: &ClothSimulation<'_>,
) -> Result<(PredictionSet, PredictionSource), PredictionCacheError> {
    if let Some(path) = explicit {
        let set = read_prediction(path)?;
        if set.garment.style != spec.style {
            return Err(PredictionCacheError::Style {
                path: path.display().to_string(),
                mismatch: EstimateError::StyleMismatch {
                    set: set.garment.style,
                    garment: spec.style,
                },
            });
        }
        let garment_differs = set.garment != *spec;
        return Ok((
            set,
            PredictionSource::File {
                path: path.to_path_buf(),
                garment_differs,
            },
        ));
    }
    let Some(dir) = cache_dir else {
        let set = predictor.predict(spec, Holds::NodesAndMidpoints, cloth)?;
        let note = Some("no cache folder: set DRAPE_CACHE, XDG_CACHE_HOME or HOME".into());
        return Ok((
            set,
            PredictionSource::Computed {
                written: None,
                note,
            },
        ));
    };
    let path = cache_path(dir, spec, predictor);
    let name = path.display().to_string();
    let mut note = None;
    if path.exists() {
        match read_prediction(&path) {
            Ok(set) if set.garment == *spec => return Ok((set, PredictionSource::Cached(path))),
            Ok(_) => note = Some(format!("{name} was for another garment; replaced")),
            Err(e) => note = Some(format!("unreadable cache file replaced: {e}")),
        }
    }
    let set = predictor.predict(spec, Holds::NodesAndMidpoints, cloth)?;
    let temporary = dir.join(format!(
        "prediction-{}.json.tmp-{}",
        garment_key(spec, predictor),
        std::process::id()
    ));
    let stored = write_prediction(&temporary, &set)
        .map_err(|e| e.to_string())
        .and_then(|()| std::fs::rename(&temporary, &path).map_err(|e| format!("{name}: {e}")));
    let source = match stored {
        Ok(()) => PredictionSource::Computed {
            written: Some(path),
            note,
        },
        Err(e) => {
            let _ = std::fs::remove_file(&temporary);
            PredictionSource::Computed {
                written: None,
                note: Some(format!("not cached: {e}")),
            }
        }
    };
    Ok((set, source))
}

#[cfg(test)]
mod tests {
    use super::*;
    use drape_garment::Style;
    use drape_predict::cloth_model::SPRING_MODEL_LIFTS;

    #[test]
    fn another_model_model_version_or_number_of_shapes_is_another_key() {
        let spec = GarmentSpec::with_defaults(Style::Towel);
        let spring = garment_key(&spec, Predictor::from(PredictionModel::Spring));
        let shapes = format!(" shapes {SPRING_MODEL_LIFTS}");
        assert_eq!(spring, key_for(&spec, MODEL_VERSION, &shapes));
        assert_ne!(spring, key_for(&spec, MODEL_VERSION + 1, &shapes));
        let cloth = Predictor::from(PredictionModel::Cloth);
        assert_ne!(spring, garment_key(&spec, cloth));
        let keys: std::collections::BTreeSet<String> = (1..=4)
            .flat_map(|shapes| {
                [PredictionModel::Spring, PredictionModel::Cloth].map(|model| {
                    let predictor = Predictor::new(model, Some(shapes)).unwrap();
                    garment_key(&spec, predictor)
                })
            })
            .collect();
        assert_eq!(keys.len(), 8);
    }

    #[test]
    fn fitted_knobs_are_another_key_of_the_spring_model_only() {
        let spec = GarmentSpec::with_defaults(Style::Towel);
        let fitted = |model| Predictor {
            hang: HangParams {
                bending_scale: 1.5,
                ..HangParams::default()
            },
            ..Predictor::from(model)
        };
        for model in [PredictionModel::Spring, PredictionModel::Cloth] {
            let default = garment_key(&spec, Predictor::from(model));
            let other = garment_key(&spec, fitted(model));
            assert_eq!(
                default == other,
                model == PredictionModel::Cloth,
                "{model:?}"
            );
        }
    }
}
