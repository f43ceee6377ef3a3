//! Cloth materials with physical values.

use serde::{Deserialize, Serialize};

use crate::GarmentError;

/// A cloth material, in the units a textile lab measures. The garment is a
/// single layer standing for front and back together, so areal density and
/// stiffnesses are those of two layers of fabric.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Material {
    /// Mass per area of the single model layer, kg/m².
    pub areal_density_kg_m2: f64,
    /// Membrane stretch stiffness (Young's modulus × thickness), N/m.
    pub stretch_stiffness_n_m: f64,
    /// Membrane shear stiffness (shear modulus × thickness), N/m.
    pub shear_stiffness_n_m: f64,
    /// Bending rigidity per unit width, N·m (N·m²/m).
    pub bending_stiffness_n_m: f64,
}

impl Material {
    /// A relatively hard pullover: two layers of ~250 g/m² cotton
    /// sweatshirt fleece; tensile E·t ~1 kN/m per layer at small strain.
    ///
    /// Bending rigidity 4e-4 N·m, a cantilever bending length
    /// `(B / ρg)^⅓` of 4.3 cm (ASTM D1388), which is the garment's, not
    /// its fabric's. The fabric alone measures ~0.2 gf·cm²/cm per layer on
    /// KES-F (1 gf·cm²/cm = 9.81e-5 N·m), 4e-5 N·m for two. But the two
    /// layers bend together where they are sewn, and seams, hems, cuffs and
    /// ribbing stiffen a garment well beyond its cloth. With the fabric's
    /// value the simulated pullover hung as a crumpled strip a fifth of its
    /// width, unlike a held sweatshirt, and its folds changed with a 3 %
    /// change of size.
    pub fn stiff() -> Material {
        Material {
            areal_density_kg_m2: 0.50,
            stretch_stiffness_n_m: 2000.0,
            shear_stiffness_n_m: 200.0,
            bending_stiffness_n_m: 4.0e-4,
        }
    }

    /// A soft pullover: two layers of ~150 g/m² cotton jersey, E·t ~150 N/m
    /// per layer. Bending rigidity 4e-5 N·m, a cantilever bending length of
    /// 2.4 cm, a tenth of the hard pullover's rigidity (the fabric alone,
    /// ~0.02 gf·cm²/cm per layer on KES-F, would give 4e-6; see
    /// [`Material::stiff`] for why the garment's value is higher).
    pub fn soft() -> Material {
        Material {
            areal_density_kg_m2: 0.30,
            stretch_stiffness_n_m: 300.0,
            shear_stiffness_n_m: 30.0,
            bending_stiffness_n_m: 4.0e-5,
        }
    }

    /// A preset by name: `stiff` or `soft`.
    pub fn preset(name: &str) -> Result<Material, GarmentError> {
        match name {
            "stiff" => Ok(Material::stiff()),
            "soft" => Ok(Material::soft()),
            other => Err(GarmentError::UnknownMaterial(other.to_string())),
        }
    }

    /// Checks every value is finite, positive and within the range of
    /// garments (two layers of anything from tissue-thin silk to heavy
    /// canvas or leather, with a wide margin); a value outside is a typo or
    /// a unit mistake, and the spring model would not settle on it.
    pub fn validate(&self) -> Result<(), GarmentError> {
        let fields = [
            (
                "areal_density_kg_m2",
                self.areal_density_kg_m2,
                [0.01, 5.0],
                "outside 0.01 to 5 kg/m²",
            ),
            (
                "stretch_stiffness_n_m",
                self.stretch_stiffness_n_m,
                [10.0, 1e6],
                "outside 10 to 1e6 N/m",
            ),
            (
                "shear_stiffness_n_m",
                self.shear_stiffness_n_m,
                [0.1, 1e6],
                "outside 0.1 to 1e6 N/m",
            ),
            (
                "bending_stiffness_n_m",
                self.bending_stiffness_n_m,
                [1e-8, 1e-2],
                "outside 1e-8 to 1e-2 N·m",
            ),
        ];
        for (field, value, [low, high], outside) in fields {
            if !value.is_finite() {
                return Err(GarmentError::BadMaterial {
                    field,
                    value,
                    why: "not a number",
                });
            }
            if value <= 0.0 {
                return Err(GarmentError::BadMaterial {
                    field,
                    value,
                    why: "must be positive",
                });
            }
            if !(low..=high).contains(&value) {
                return Err(GarmentError::BadMaterial {
                    field,
                    value,
                    why: outside,
                });
            }
        }
        Ok(())
    }
}
