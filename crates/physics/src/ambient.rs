//! Gravity and the table: the surroundings every garment model lives in.
//!
//! Gravity: `E = Σ m_i g z_i` with `g = 9.81 m/s²` along −Z.
//!
//! Table: the horizontal plane `z = table_z`. Penetration `d = table_z − z > 0`
//! costs `E = ½ k d²` (a stiff one-sided spring, `k` in N/m per node). The
//! penalty is C¹, so Newton converges through contact changes, and its
//! stiffness is chosen per model so that a resting node sinks by a small,
//! stated fraction of its size.

use drape_geom::Real;

/// Standard gravity, m/s².
pub const GRAVITY_M_S2: Real = 9.81;

/// The table plane and its contact penalty.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Table {
    /// Height of the table top, metres.
    pub z_m: Real,
    /// Penalty stiffness per node, N/m.
    pub stiffness_n_m: Real,
}

impl Table {
    /// Energy, derivative and second derivative of the penalty with respect
    /// to the node's height `z`.
    pub fn penalty(&self, z: Real) -> (Real, Real, Real) {
        let d = self.z_m - z;
        if d > 0.0 {
            let k = self.stiffness_n_m;
            (0.5 * k * d * d, -k * d, k)
        } else {
            (0.0, 0.0, 0.0)
        }
    }

    /// Whether a node at height `z` touches the table (within `tolerance_m`).
    pub fn touches(&self, z: Real, tolerance_m: Real) -> bool {
        z <= self.z_m + tolerance_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn penalty_derivatives_match_finite_differences() {
        let table = Table {
            z_m: 0.0,
            stiffness_n_m: 1e4,
        };
        for z in [-0.01, -1e-4, 0.002] {
            let h = 1e-7;
            let (_, d, dd) = table.penalty(z);
            let fd = (table.penalty(z + h).0 - table.penalty(z - h).0) / (2.0 * h);
            let fdd = (table.penalty(z + h).1 - table.penalty(z - h).1) / (2.0 * h);
            assert!((d - fd).abs() < 1e-6, "{d} vs {fd}");
            assert!((dd - fdd).abs() < 1e-3 * (1.0 + dd.abs()));
        }
    }
}
