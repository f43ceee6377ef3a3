//! Garment files, `drape.garment/1`:
//!
//! ```json
//! {"format": "drape.garment/1", "style": "pullover",
//!  "sizes": {"trunk_width_m": 0.52, ...}, "material": "stiff"}
//! ```
//!
//! `sizes` may name only some of the style's sizes (the rest take the
//! style's defaults) or be absent; `material` is a preset name (`stiff`,
//! `soft`) or an object with every field of [`Material`], and defaults to
//! `stiff`. A key not listed here (a misspelt `szies`, an unknown size
//! name) is refused, naming the key it probably meant.

use std::path::Path;

use drape_garment::{GarmentModel, GarmentSpec, Material, Sizes, Style};
use serde_json::{Value, json};

use crate::file_error::{FileError, check_format, known_keys, read_json, write_json};

/// The format tag.
pub const FORMAT: &str = "drape.garment/1";

/// The top-level keys of a garment file.
const KEYS: [&str; 4] = ["format", "style", "sizes", "material"];
/// The keys of a `material` object.
const MATERIAL_KEYS: [&str; 4] = [
    "areal_density_kg_m2",
    "stretch_stiffness_n_m",
    "shear_stiffness_n_m",
    "bending_stiffness_n_m",
];

/// Reads and validates a garment file.
pub fn read_garment(path: impl AsRef<Path>) -> Result<GarmentSpec, FileError> {
    let path = path.as_ref();
    garment_from_value(path, &read_json(path)?)
}

/// Validates a garment file's JSON; `path`, the file, is for messages.
pub fn garment_from_value(path: impl AsRef<Path>, value: &Value) -> Result<GarmentSpec, FileError> {
    let path = path.as_ref();
    known_keys(path, value, "", &KEYS)?;
    check_format(path, value, FORMAT)?;
    let style: Style = value
        .get("style")
        .ok_or_else(|| FileError::field(path, "style", "missing"))?
        .as_str()
        .ok_or_else(|| FileError::field(path, "style", "must be a string"))?
        .parse()
        .map_err(|e: drape_garment::GarmentError| FileError::field(path, "style", e.to_string()))?;
    let mut given = Vec::new();
    match value.get("sizes") {
        None => {}
        Some(object @ Value::Object(sizes)) => {
            let names: Vec<&str> = style.size_defs().iter().map(|d| d.name).collect();
            known_keys(path, object, "sizes", &names)?;
            for (name, v) in sizes {
                let field = format!("sizes.{name}");
                let metres = v
                    .as_f64()
                    .ok_or_else(|| FileError::field(path, &field, "must be a number of metres"))?;
                given.push((name.clone(), metres));
            }
        }
        Some(_) => {
            return Err(FileError::field(
                path,
                "sizes",
                "must be an object of metres",
            ));
        }
    }
    let sizes =
        Sizes::new(style, &given).map_err(|e| FileError::field(path, "sizes", e.to_string()))?;
    let material = match value.get("material") {
        None => Material::stiff(),
        Some(Value::String(name)) => {
            Material::preset(name).map_err(|e| FileError::field(path, "material", e.to_string()))?
        }
        Some(object @ Value::Object(_)) => {
            known_keys(path, object, "material", &MATERIAL_KEYS)?;
            let field = |name: &str| -> Result<f64, FileError> {
                object.get(name).and_then(Value::as_f64).ok_or_else(|| {
                    FileError::field(path, &format!("material.{name}"), "missing or not a number")
                })
            };
            Material {
                areal_density_kg_m2: field("areal_density_kg_m2")?,
                stretch_stiffness_n_m: field("stretch_stiffness_n_m")?,
                shear_stiffness_n_m: field("shear_stiffness_n_m")?,
                bending_stiffness_n_m: field("bending_stiffness_n_m")?,
            }
        }
        Some(_) => {
            return Err(FileError::field(
                path,
                "material",
                "must be \"stiff\", \"soft\" or an object",
            ));
        }
    };
    let spec = GarmentSpec {
        style,
        sizes,
        material,
    };
    // Everything else a model needs is checked by building it.
    GarmentModel::build(&spec).map_err(|e| FileError::field(path, "material", e.to_string()))?;
    Ok(spec)
}

/// The JSON of a garment file, every size written out.
pub fn garment_to_value(spec: &GarmentSpec) -> Value {
    let material = if spec.material == Material::stiff() {
        json!("stiff")
    } else if spec.material == Material::soft() {
        json!("soft")
    } else {
        serde_json::to_value(spec.material).expect("a material serialises")
    };
    json!({
        "format": FORMAT,
        "style": spec.style.name(),
        "sizes": serde_json::to_value(&spec.sizes).expect("sizes serialise"),
        "material": material,
    })
}

/// Writes a garment file.
pub fn write_garment(path: impl AsRef<Path>, spec: &GarmentSpec) -> Result<(), FileError> {
    write_json(path, &garment_to_value(spec))
}
