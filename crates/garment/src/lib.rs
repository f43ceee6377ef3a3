//! Garment styles and sizes, and the coarse spring model the vision module
//! simulates (paper Section III).
//!
//! A **common model** per [`Style`] is scaled into an **individual model**
//! ([`GarmentModel`]) from a few sizes in metres ([`Sizes`]). The model is
//! single-layer (front and back are not separated) and lies in its *flat
//! layout*: 2D coordinates in metres, origin at the middle of the hem (the
//! waist for trousers, the bottom edge for a towel), +x from the node-1 side
//! to the node-3 side, +y up, the front face toward +z. Node numbers are
//! 1-based ([`NodeId`]); arrays are indexed from 0.
//!
//! The pullover uses the paper's 20 nodes, numbered as in `METHOD.md`:
//!
//! ```text
//!  1 -- 2 -- 3      shoulders, neck        sleeves: 1-13-15 / 4-14-16 (left)
//!  4 -- 5 -- 6      armpits                         3-17-19 / 6-18-20 (right)
//!  7 -- 8 -- 9      waist
//! 10 --11 --12      hem
//! ```
//!
//! # Springs
//!
//! The paper defers its spring design to an earlier paper, so ours is made
//! from the mesh alone, the same rules for every style:
//!
//! - **structural**: every edge of the triangulation. These carry the weight,
//!   so they get the membrane's stretch stiffness.
//! - **shear**: the other diagonal of every quad, at the shear stiffness. With
//!   the structural diagonal it keeps the quad from collapsing sideways.
//! - **bending**: a spring `a-c` across every node `b` where two structural
//!   edges `a-b`, `b-c` continue each other (angle at `b` at least 150°), at
//!   the bending stiffness scaled to the span (`B / L²`). It resists the
//!   folding of a line of nodes, the way a fabric's bending rigidity does.
//!
//! Every spring stores its tension stiffness; how much softer it is in
//! compression (cloth buckles instead of resisting) is a parameter of the
//! solve in `drape-physics`.
//!
//! # Grip frame
//!
//! Both grippers use the frame of `METHOD.md`: origin at the grasp point, +Z
//! the approach (the fingers), +Y the cloth normal along which the jaws close,
//! X = Y × Z. For the first gripper holding a hanging garment, the fingers
//! point down (+Z = world −Z) and +Y is the horizontal normal of the cloth at
//! the grip, on the side the front face looks toward. Predicted shapes are
//! stored in this frame.
//!
//! ```
//! use drape_garment::{GarmentModel, GarmentSpec, Style};
//! let spec = GarmentSpec::with_defaults(Style::Pullover);
//! let model = GarmentModel::build(&spec).unwrap();
//! assert_eq!(model.nodes.len(), 20);
//! assert_eq!(model.part("left_shoulder").map(|n| n.0), Some(1));
//! ```

mod hold;
mod layout;
mod material;
mod model;
pub mod pattern;
mod sizes;

pub use drape_geom::NodeId;
pub use hold::HoldSpec;
pub use material::Material;
pub use model::{GarmentModel, GraspEdge, Part, Spring, SpringKind};
pub use pattern::{Pattern, PatternError};
pub use sizes::{SizeDef, Sizes, Style};

/// What a user knows of a garment: its style, its sizes and its material.
#[derive(Clone, Debug, PartialEq)]
pub struct GarmentSpec {
    /// The style.
    pub style: Style,
    /// Sizes in metres, every size of the style present.
    pub sizes: Sizes,
    /// The material.
    pub material: Material,
}

impl GarmentSpec {
    /// The style's default garment (an adult pullover for [`Style::Pullover`])
    /// in the `stiff` material.
    pub fn with_defaults(style: Style) -> GarmentSpec {
        GarmentSpec {
            style,
            sizes: Sizes::defaults(style),
            material: Material::stiff(),
        }
    }

    /// The same garment with every size scaled by `1 + e`, `e` drawn
    /// uniformly in ±`error` from `seed`: a tape measure's reading of it (the
    /// simulated cell's measured garment), or another garment of the same
    /// make (the cloth prediction model's variants). The same seed gives
    /// the same sizes forever.
    pub fn perturbed(&self, error: f64, seed: u64) -> Result<GarmentSpec, GarmentError> {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_pcg::Pcg64::seed_from_u64(seed ^ 0x5157_a3e5_0000_0001);
        let given: Vec<(String, f64)> = self
            .sizes
            .iter()
            .map(|(name, value)| {
                let e = if error > 0.0 {
                    rng.random_range(-error..=error)
                } else {
                    0.0
                };
                (name.to_string(), value * (1.0 + e))
            })
            .collect();
        Ok(GarmentSpec {
            style: self.style,
            sizes: Sizes::new(self.style, &given)?,
            material: self.material,
        })
    }
}

/// Why a garment cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GarmentError {
    /// A size is not a usable length.
    #[error("size {name} = {value:?} m is impossible: {why}")]
    BadSize {
        /// The size's name, as in the garment file.
        name: String,
        /// The value given.
        value: f64,
        /// What is wrong with it.
        why: String,
    },
    /// A size the style does not have.
    #[error("style {style} has no size {name:?}; its sizes are: {known}")]
    UnknownSize {
        /// The style.
        style: Style,
        /// The name given.
        name: String,
        /// The style's size names, comma-separated.
        known: String,
    },
    /// A material value is not usable.
    #[error("material {field} = {value:?} is impossible: {why}")]
    BadMaterial {
        /// The field.
        field: &'static str,
        /// The value given.
        value: f64,
        /// What is wrong with it.
        why: &'static str,
    },
    /// An unknown style name.
    #[error("unknown style {0:?}; expected pullover, tshirt, trousers or towel")]
    UnknownStyle(String),
    /// An unknown material preset.
    #[error(
        "unknown material preset {0:?}; expected stiff, soft, tshirt-knit, sweater-knit or trousers-woven"
    )]
    UnknownMaterial(String),
}
