//! Bending: the quadratic isometric bending energy of Bergou, Wardetzky,
//! Harmon, Zorin and Grinspun ("A quadratic bending model for inextensible
//! surfaces", SGP 2006).
//!
//! For every interior edge `(x0, x1)` with opposite vertices `x2`, `x3` the
//! cotangent weights of the flat rest layout give a 4-vector `K` with
//! `Σ K_i x_i` the discrete mean-curvature normal of the hinge
//! (`K = (c03 + c04, c01 + c02, −c01 − c03, −c02 − c04)`, `c0j` the
//! cotangent of the rest angle at `x0` between the edge and `x_j − x0`, and
//! likewise at `x1`). The energy is
//!
//! `E = ½ D Σ_e |Σ_i K_i x_i|² / (A0 + A1)`
//!
//! with `D` the bending stiffness (N·m) and `A0`, `A1` the rest areas of the
//! two triangles. `|Σ K_i x_i| ≈ |e| θ` for a hinge angle `θ`, so this is the
//! discrete-shell hinge energy; its constant is chosen so that on
//! near-equilateral meshes (the garment mesher's) it approximates the plate
//! energy `½ D ∫ κ² dA` for every bending direction (Bergou et al. use 3×
//! this constant for their normalisation; the tests roll a sheet into
//! cylinders about several axes and compare with plate theory). On
//! right-triangle grids the hinge energy is anisotropic: the same curvature
//! costs 1× to 3× as much depending on its direction. The energy is quadratic in the
//! positions, so its Hessian `D · 3/(A0+A1) K Kᵀ ⊗ I₃` is constant and
//! positive semi-definite: it is assembled once.

use drape_geom::{Point2, Point3, Real, Vector2, Vector3};

/// One hinge: an interior edge and its two opposite vertices.
#[derive(Clone, Copy, Debug)]
pub struct BendingHinge {
    /// `[edge start, edge end, opposite 1, opposite 2]`.
    pub vertices: [usize; 4],
    /// The weights `K / √(A0 + A1)` (so that `E = ½ D |Σ w_i x_i|²`).
    pub weights: [Real; 4],
}

impl BendingHinge {
    /// The hinge of edge `(v0, v1)` with opposite vertices `v2`, `v3` and rest
    /// layout positions `uv`; `None` if a triangle is degenerate.
    pub fn new(vertices: [usize; 4], uv: [Point2; 4]) -> Option<Self> {
        let e0 = uv[1] - uv[0];
        let e1 = uv[2] - uv[0];
        let e2 = uv[3] - uv[0];
        let e3 = uv[2] - uv[1];
        let e4 = uv[3] - uv[1];
        let a0 = 0.5 * cross(e0, e1).abs();
        let a1 = 0.5 * cross(e0, e2).abs();
        if a0.is_nan() || a1.is_nan() || a0 <= 1e-14 || a1 <= 1e-14 {
            return None;
        }
        let c01 = cot(e0, e1);
        let c02 = cot(e0, e2);
        let c03 = cot(-e0, e3);
        let c04 = cot(-e0, e4);
        let scale = (1.0 / (a0 + a1)).sqrt();
        let k = [c03 + c04, c01 + c02, -c01 - c03, -c02 - c04];
        Some(BendingHinge {
            vertices,
            weights: k.map(|v| v * scale),
        })
    }

    /// `Σ w_i x_i`.
    pub fn curvature_vector(&self, x: &[Point3]) -> Vector3 {
        (0..4)
            .map(|i| self.weights[i] * x[self.vertices[i]].coords)
            .sum()
    }

    /// Energy for bending stiffness `d_nm` (N·m), J.
    pub fn energy(&self, x: &[Point3], d_nm: Real) -> Real {
        0.5 * d_nm * self.curvature_vector(x).norm_squared()
    }

    /// Adds the gradient to `gradient` and returns the energy.
    pub fn add_gradient(&self, x: &[Point3], d_nm: Real, gradient: &mut [Vector3]) -> Real {
        let h = self.curvature_vector(x);
        for i in 0..4 {
            gradient[self.vertices[i]] += d_nm * self.weights[i] * h;
        }
        0.5 * d_nm * h.norm_squared()
    }

    /// The (constant) Hessian block `(i, j)` is `coefficient(i, j) · I₃`.
    pub fn coefficient(&self, i: usize, j: usize, d_nm: Real) -> Real {
        d_nm * self.weights[i] * self.weights[j]
    }
}

fn cross(a: Vector2, b: Vector2) -> Real {
    a.x * b.y - a.y * b.x
}

fn cot(a: Vector2, b: Vector2) -> Real {
    a.dot(&b) / cross(a, b).abs()
}

/// Every hinge of a triangle mesh: interior edges shared by exactly two
/// triangles, in a deterministic order (by edge). An edge whose two
/// triangles lie on the same side of it in the layout is a fold, not a
/// hinge: it is where two panels laid on each other are sewn together,
/// and a flat rest does not describe it, so it bends freely.
pub fn hinges(triangles: &[[usize; 3]], uv: &[Point2]) -> Vec<BendingHinge> {
    let mut half: Vec<((usize, usize), usize)> = Vec::with_capacity(3 * triangles.len());
    for t in triangles {
        for k in 0..3 {
            let (a, b, opposite) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
            half.push(((a.min(b), a.max(b)), opposite));
        }
    }
    half.sort_unstable();
    half.chunk_by(|x, y| x.0 == y.0)
        .filter(|group| group.len() == 2)
        .filter_map(|group| {
            let ((a, b), c) = group[0];
            let d = group[1].1;
            let edge = uv[b] - uv[a];
            let folded = cross(edge, uv[c] - uv[a]) * cross(edge, uv[d] - uv[a]) > 0.0;
            if folded {
                return None;
            }
            BendingHinge::new([a, b, c, d], [uv[a], uv[b], uv[c], uv[d]])
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A lattice of equilateral triangles of side `a` covering `[0, w] × [0, h]`.
    fn equilateral(w: Real, h: Real, a: Real) -> (Vec<Point2>, Vec<[usize; 3]>) {
        let dy = a * 3f64.sqrt() / 2.0;
        let (nx, ny) = ((w / a).round() as usize + 1, (h / dy).round() as usize + 1);
        let uv: Vec<Point2> = (0..ny)
            .flat_map(|j| {
                (0..nx).map(move |i| {
                    Point2::new(a * (i as Real + 0.5 * (j % 2) as Real), dy * j as Real)
                })
            })
            .collect();
        let mut t = Vec::new();
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                let (a0, b0) = (j * nx + i, (j + 1) * nx + i);
                if j % 2 == 0 {
                    t.push([a0, a0 + 1, b0]);
                    t.push([a0 + 1, b0 + 1, b0]);
                } else {
                    t.push([a0, b0 + 1, b0]);
                    t.push([a0, a0 + 1, b0 + 1]);
                }
            }
        }
        (uv, t)
    }

    #[test]
    fn flat_and_rigidly_moved_sheet_has_no_bending_energy() {
        let (uv, tri) = crate::cloth::grid_mesh(6, 5, 0.3, 0.2).unwrap();
        let hs = hinges(&tri, &uv);
        assert_eq!(hs.len(), (5 * 5 + 6 * 4 + 5 * 4) - 2 * 5 - 2 * 4);
        let rot = nalgebra::Rotation3::from_euler_angles(0.4, 1.0, -0.3);
        let x: Vec<Point3> = uv
            .iter()
            .map(|p| rot * Point3::new(p.x, p.y, 0.0))
            .collect();
        let e: Real = hs.iter().map(|h| h.energy(&x, 1.0)).sum();
        assert!(e < 1e-20, "{e}");
    }

    #[test]
    fn cylinder_energy_matches_plate_theory() {
        // Roll the sheet into a cylinder of radius r about an axis at angle φ
        // in the layout: κ = 1/r everywhere, so E ≈ ½ D A / r² (up to the
        // boundary strip that has no hinges).
        let (uv, tri) = equilateral(0.3, 0.3, 0.005);
        let (w, h) = (0.3, 0.3);
        let r = 0.2;
        let d = 1e-4;
        for phi in [
            0.0,
            std::f64::consts::FRAC_PI_4,
            std::f64::consts::FRAC_PI_2,
            1.0,
        ] {
            let (c, s) = (Real::cos(phi), Real::sin(phi));
            let x: Vec<Point3> = uv
                .iter()
                .map(|p| {
                    // a: across the axis, b: along it.
                    let (a, b) = (c * p.x + s * p.y, -s * p.x + c * p.y);
                    Point3::new(r * (a / r).sin(), b, r * (1.0 - (a / r).cos()))
                })
                .collect();
            let e: Real = hinges(&tri, &uv).iter().map(|hg| hg.energy(&x, d)).sum();
            let expected = 0.5 * d * w * h / (r * r);
            assert!(
                (e / expected - 1.0).abs() < 0.05,
                "φ = {phi}: energy {e} vs plate theory {expected}"
            );
        }
    }

    #[test]
    fn gradient_is_linear_and_matches_finite_differences() {
        let uv = [
            Point2::new(0.0, 0.0),
            Point2::new(0.02, 0.0),
            Point2::new(0.01, 0.015),
            Point2::new(0.012, -0.017),
        ];
        let hinge = BendingHinge::new([0, 1, 2, 3], uv).unwrap();
        let x = vec![
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(0.02, 0.001, 0.0),
            Point3::new(0.01, 0.012, 0.008),
            Point3::new(0.013, -0.016, 0.004),
        ];
        let d = 2e-5;
        let mut g = vec![Vector3::zeros(); 4];
        hinge.add_gradient(&x, d, &mut g);
        let step = 1e-6;
        for v in 0..4 {
            for k in 0..3 {
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[v][k] += step;
                xm[v][k] -= step;
                let fd = (hinge.energy(&xp, d) - hinge.energy(&xm, d)) / (2.0 * step);
                assert!((fd - g[v][k]).abs() < 1e-9 + 1e-6 * g[v][k].abs());
                // Hessian row: d g_v / d x_j along k equals coefficient(v, j).
            }
        }
        let mut gp = vec![Vector3::zeros(); 4];
        let mut xp = x.clone();
        xp[2].z += step;
        hinge.add_gradient(&xp, d, &mut gp);
        for v in 0..4 {
            let fd = (gp[v].z - g[v].z) / step;
            assert!((fd - hinge.coefficient(v, 2, d)).abs() < 1e-6 * (1.0 + fd.abs()));
        }
    }

    #[test]
    fn an_edge_with_both_triangles_on_one_side_is_a_free_fold() {
        // Two triangles on the edge 0-1: opposite vertices on either side
        // (a flat sheet) make a hinge; on the same side (a front and a back
        // panel sewn along the edge, lying on each other) they do not.
        let uv = [
            Point2::new(0.0, 0.0),
            Point2::new(0.02, 0.0),
            Point2::new(0.01, 0.015),
            Point2::new(0.012, -0.017),
            Point2::new(0.011, 0.014),
        ];
        let flat = hinges(&[[0, 1, 2], [1, 0, 3]], &uv);
        assert_eq!(flat.len(), 1);
        assert_eq!(flat[0].vertices, [0, 1, 2, 3]);
        assert!(hinges(&[[0, 1, 2], [1, 0, 4]], &uv).is_empty());
    }
}
