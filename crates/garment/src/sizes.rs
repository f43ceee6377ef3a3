//! Styles and their sizes.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::GarmentError;

/// A garment style: which common model to scale.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Style {
    /// A long-sleeved pullover: the paper's 20-node model.
    Pullover,
    /// A T-shirt: the pullover's topology with short, wide sleeves.
    Tshirt,
    /// Trousers: waist, hips and two legs, 14 nodes.
    Trousers,
    /// A rectangular towel, 12 nodes.
    Towel,
}

impl Style {
    /// Every style.
    pub const ALL: [Style; 4] = [
        Style::Pullover,
        Style::Tshirt,
        Style::Trousers,
        Style::Towel,
    ];

    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Style::Pullover => "pullover",
            Style::Tshirt => "tshirt",
            Style::Trousers => "trousers",
            Style::Towel => "towel",
        }
    }

    /// The sizes this style is built from, with their defaults.
    pub fn size_defs(self) -> &'static [SizeDef] {
        match self {
            Style::Pullover => PULLOVER,
            Style::Tshirt => TSHIRT,
            Style::Trousers => TROUSERS,
            Style::Towel => TOWEL,
        }
    }
}

const fn def(name: &'static str, default_m: f64, doc: &'static str) -> SizeDef {
    SizeDef {
        name,
        default_m,
        doc,
    }
}

const PULLOVER: &[SizeDef] = &[
    def(
        "trunk_width_m",
        0.52,
        "trunk width, laid flat, armpit to armpit",
    ),
    def("trunk_length_m", 0.66, "trunk length, shoulder to hem"),
    def(
        "sleeve_length_m",
        0.62,
        "sleeve length, shoulder point to cuff",
    ),
    def(
        "sleeve_width_m",
        0.11,
        "sleeve width at the cuff, laid flat",
    ),
    def("neck_width_m", 0.20, "neck opening, laid flat"),
];
const TSHIRT: &[SizeDef] = &[
    def(
        "trunk_width_m",
        0.50,
        "trunk width, laid flat, armpit to armpit",
    ),
    def("trunk_length_m", 0.70, "trunk length, shoulder to hem"),
    def(
        "sleeve_length_m",
        0.22,
        "sleeve length, shoulder point to sleeve hem",
    ),
    def("sleeve_width_m", 0.18, "sleeve width at its hem, laid flat"),
    def("neck_width_m", 0.19, "neck opening, laid flat"),
];
const TROUSERS: &[SizeDef] = &[
    def("waist_width_m", 0.44, "width at waist and hips, laid flat"),
    def("length_m", 1.02, "outseam, waist to hem"),
    def("inseam_m", 0.78, "inseam, crotch to hem"),
    def("leg_width_m", 0.19, "leg width at the hem, laid flat"),
];
const TOWEL: &[SizeDef] = &[
    def("width_m", 0.50, "width"),
    def("length_m", 0.90, "length"),
];

impl std::fmt::Display for Style {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Style {
    type Err = GarmentError;
    fn from_str(s: &str) -> Result<Style, GarmentError> {
        Style::ALL
            .into_iter()
            .find(|style| style.name() == s)
            .ok_or_else(|| GarmentError::UnknownStyle(s.to_string()))
    }
}

/// One size of a style.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SizeDef {
    /// The name, as in garment files (`trunk_width_m`).
    pub name: &'static str,
    /// The default, metres: an adult garment.
    pub default_m: f64,
    /// What is measured.
    pub doc: &'static str,
}

/// No part of a garment is longer than this; a longer size is a typo.
pub const MAX_SIZE_M: f64 = 3.0;

/// No part of a garment the robot handles is shorter than this (a doll's
/// sleeve is wider); a shorter size is a unit slip (millimetres written as
/// kilometres, say), and its prediction set hangs unconverged.
pub const MIN_SIZE_M: f64 = 0.01;

/// A style's sizes, metres, by name; always complete and valid for its style.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(transparent)]
pub struct Sizes(BTreeMap<String, f64>);

impl Sizes {
    /// The style's defaults.
    pub fn defaults(style: Style) -> Sizes {
        Sizes(
            style
                .size_defs()
                .iter()
                .map(|d| (d.name.to_string(), d.default_m))
                .collect(),
        )
    }

    /// The given sizes, the rest from the defaults, validated.
    pub fn new(style: Style, given: &[(String, f64)]) -> Result<Sizes, GarmentError> {
        let mut sizes = Sizes::defaults(style);
        for (name, value) in given {
            match sizes.0.get_mut(name) {
                Some(slot) => *slot = *value,
                None => {
                    let known: Vec<_> = style.size_defs().iter().map(|d| d.name).collect();
                    return Err(GarmentError::UnknownSize {
                        style,
                        name: name.clone(),
                        known: known.join(", "),
                    });
                }
            }
        }
        sizes.validate(style)?;
        Ok(sizes)
    }

    /// A size by name. Panics on a name the style does not have: a bug.
    pub fn get(&self, name: &str) -> f64 {
        self.0[name]
    }

    /// Every size, by name.
    pub fn iter(&self) -> impl Iterator<Item = (&str, f64)> {
        self.0.iter().map(|(k, v)| (k.as_str(), *v))
    }

    fn validate(&self, style: Style) -> Result<(), GarmentError> {
        let bad = |name: &str, why: String| GarmentError::BadSize {
            name: name.to_string(),
            value: self.get(name),
            why,
        };
        for (name, value) in self.iter() {
            if !value.is_finite() {
                return Err(bad(name, "not a number".into()));
            }
            if value <= 0.0 {
                return Err(bad(name, "must be positive".into()));
            }
            if value > MAX_SIZE_M {
                return Err(bad(name, format!("longer than {MAX_SIZE_M} m")));
            }
            if value < MIN_SIZE_M {
                return Err(bad(
                    name,
                    format!("shorter than {MIN_SIZE_M} m; sizes are in metres"),
                ));
            }
        }
        let must_be_less = |small: &str, large: &str| {
            (self.get(small) >= self.get(large)).then(|| {
                bad(
                    small,
                    format!("must be less than {large} = {:?} m", self.get(large)),
                )
            })
        };
        let conflict = match style {
            Style::Pullover | Style::Tshirt => must_be_less("neck_width_m", "trunk_width_m")
                .or_else(|| must_be_less("sleeve_width_m", "trunk_length_m")),
            Style::Trousers => must_be_less("inseam_m", "length_m").or_else(|| {
                // Each leg is half the waist wide at the crotch; a wider hem
                // would make the legs overlap when laid flat.
                (self.get("leg_width_m") >= 0.5 * self.get("waist_width_m")).then(|| {
                    bad(
                        "leg_width_m",
                        "must be less than half of waist_width_m".into(),
                    )
                })
            }),
            Style::Towel => None,
        };
        conflict.map_or(Ok(()), Err)
    }
}
