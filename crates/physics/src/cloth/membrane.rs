//! The membrane: an orthotropic St Venant–Kirchhoff triangle.
//!
//! Each triangle has rest coordinates in the garment's flat layout (u along
//! the weft, v along the warp, metres). With the rest edge matrix
//! `Dm = [u1 − u0, u2 − u0]` (2×2) and the deformed one `Ds = [x1 − x0, x2 − x0]`
//! (3×2), the deformation gradient is `F = Ds Dm⁻¹ = Σ_a x_a b_aᵀ`, where
//! `b_1, b_2` are the rows of `Dm⁻¹` and `b_0 = −b_1 − b_2`.
//!
//! Green strain `G = ½ (FᵀF − I)`; in Voigt form `g = (G_uu, G_vv, 2 G_uv)`.
//! Energy density (J/m² of rest area) `ψ = ½ gᵀ C g` with the plane-stress
//! stiffness (N/m)
//!
//! ```text
//!       | Y/(1−ν²)   νY/(1−ν²)  0 |
//!   C = | νY/(1−ν²)  Y/(1−ν²)   0 |      Y = stretch stiffness (Young's modulus × thickness)
//!       | 0          0          S |      S = shear stiffness, ν = Poisson's ratio
//! ```
//!
//! The second Piola–Kirchhoff stress is `s = C g` (as a 2×2 tensor `S`), and
//! the gradient with respect to a vertex is `∂E/∂x_a = A₀ F S b_a`.
//! The Hessian block is
//! `K_ab = A₀ [ B_aᵀ C B_b + (b_aᵀ S b_b) I₃ ]`, with `B_a` the 3×3 map
//! `dx_a ↦ dg`. The first (material) term is positive semi-definite; the
//! second (geometric) term is indefinite under compression. The projected
//! Hessian clamps the eigenvalues of `S` at zero in the geometric term, which
//! makes every element Hessian positive semi-definite at the cost of one 2×2
//! eigen-decomposition; compressed cloth then simply buckles, as it should.

use drape_geom::{Matrix3, Point2, Point3, Real, Vector2, Vector3};
use nalgebra::{Matrix2, Matrix3x2};

/// The plane-stress stiffness of a membrane, N/m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MembraneStiffness {
    /// `C11 = C22`, N/m.
    pub c_stretch: Real,
    /// `C12`, N/m.
    pub c_cross: Real,
    /// `C33`, N/m.
    pub c_shear: Real,
}

impl MembraneStiffness {
    /// From stretch stiffness `Y` (N/m), Poisson's ratio `ν` and shear
    /// stiffness `S` (N/m).
    pub fn new(stretch_n_m: Real, poisson: Real, shear_n_m: Real) -> Self {
        let d = 1.0 - poisson * poisson;
        MembraneStiffness {
            c_stretch: stretch_n_m / d,
            c_cross: poisson * stretch_n_m / d,
            c_shear: shear_n_m,
        }
    }

    fn apply(&self, g: Vector3) -> Vector3 {
        Vector3::new(
            self.c_stretch * g.x + self.c_cross * g.y,
            self.c_cross * g.x + self.c_stretch * g.y,
            self.c_shear * g.z,
        )
    }

    fn matrix(&self) -> Matrix3 {
        Matrix3::new(
            self.c_stretch,
            self.c_cross,
            0.0,
            self.c_cross,
            self.c_stretch,
            0.0,
            0.0,
            0.0,
            self.c_shear,
        )
    }
}

/// The rest data of one triangle.
#[derive(Clone, Copy, Debug)]
pub struct MembraneElement {
    /// Vertex indices.
    pub vertices: [usize; 3],
    /// Rest area, m².
    pub rest_area_m2: Real,
    /// Shape-function gradients `b_a` (1/m).
    b: [Vector2; 3],
}

impl MembraneElement {
    /// The element of triangle `vertices` with rest positions `uv`; `None` if
    /// it is degenerate (zero area).
    pub fn new(vertices: [usize; 3], uv: [Point2; 3]) -> Option<Self> {
        let dm = Matrix2::from_columns(&[uv[1] - uv[0], uv[2] - uv[0]]);
        let area = 0.5 * dm.determinant().abs();
        if area.is_nan() || area <= 1e-14 {
            return None;
        }
        let inv = dm.try_inverse()?;
        let b1 = Vector2::new(inv[(0, 0)], inv[(0, 1)]);
        let b2 = Vector2::new(inv[(1, 0)], inv[(1, 1)]);
        Some(MembraneElement {
            vertices,
            rest_area_m2: area,
            b: [-b1 - b2, b1, b2],
        })
    }

    fn deformation(&self, x: &[Point3]) -> Matrix3x2<Real> {
        let mut f = Matrix3x2::zeros();
        for a in 0..3 {
            f += x[self.vertices[a]].coords * self.b[a].transpose();
        }
        f
    }

    /// Green strain in Voigt form `(G_uu, G_vv, 2 G_uv)`.
    pub fn green_strain(&self, x: &[Point3]) -> Vector3 {
        green_voigt(&self.deformation(x))
    }

    /// Energy, J.
    pub fn energy(&self, x: &[Point3], c: &MembraneStiffness) -> Real {
        let g = self.green_strain(x);
        0.5 * self.rest_area_m2 * g.dot(&c.apply(g))
    }

    /// Adds `∂E/∂x_a` to `gradient` and returns the energy.
    pub fn add_gradient(
        &self,
        x: &[Point3],
        c: &MembraneStiffness,
        gradient: &mut [Vector3],
    ) -> Real {
        let f = self.deformation(x);
        let g = green_voigt(&f);
        let s = c.apply(g);
        let stress = Matrix2::new(s.x, s.z, s.z, s.y);
        let fs = f * stress;
        for a in 0..3 {
            gradient[self.vertices[a]] += self.rest_area_m2 * fs * self.b[a];
        }
        0.5 * self.rest_area_m2 * g.dot(&s)
    }

    /// The Hessian blocks `K_ab` for `a ≤ b` in the order
    /// `(0,0) (0,1) (0,2) (1,1) (1,2) (2,2)`; projected to positive
    /// semi-definite when `project` is set.
    pub fn hessian_blocks(
        &self,
        x: &[Point3],
        c: &MembraneStiffness,
        project: bool,
    ) -> [Matrix3; 6] {
        let f = self.deformation(x);
        let g = green_voigt(&f);
        let s = c.apply(g);
        let mut stress = Matrix2::new(s.x, s.z, s.z, s.y);
        if project {
            stress = clamp_psd(stress);
        }
        let (fu, fv) = (f.column(0).into_owned(), f.column(1).into_owned());
        // B_a: rows d(G_uu), d(G_vv), d(2 G_uv) with respect to x_a.
        let bmat: [Matrix3; 3] = std::array::from_fn(|a| {
            let (bu, bv) = (self.b[a].x, self.b[a].y);
            Matrix3::from_rows(&[
                (bu * fu).transpose(),
                (bv * fv).transpose(),
                (bv * fu + bu * fv).transpose(),
            ])
        });
        let cm = c.matrix();
        let cb: [Matrix3; 3] = std::array::from_fn(|a| cm * bmat[a]);
        let mut out = [Matrix3::zeros(); 6];
        let mut k = 0;
        for a in 0..3 {
            for b in a..3 {
                let geometric = self.b[a].dot(&(stress * self.b[b]));
                out[k] = self.rest_area_m2
                    * (bmat[a].transpose() * cb[b] + Matrix3::identity() * geometric);
                k += 1;
            }
        }
        out
    }
}

/// Position of block `(a, b)`, `a ≤ b < 3`, in [`MembraneElement::hessian_blocks`].
pub const fn block_index(a: usize, b: usize) -> usize {
    a * 3 - a * (a + 1) / 2 + b
}

fn green_voigt(f: &Matrix3x2<Real>) -> Vector3 {
    let (fu, fv) = (f.column(0), f.column(1));
    Vector3::new(
        0.5 * (fu.dot(&fu) - 1.0),
        0.5 * (fv.dot(&fv) - 1.0),
        fu.dot(&fv),
    )
}

/// The symmetric 2×2 matrix with its negative eigenvalues set to zero.
fn clamp_psd(m: Matrix2<Real>) -> Matrix2<Real> {
    let e = m.symmetric_eigen();
    let mut out = Matrix2::zeros();
    for i in 0..2 {
        let l = e.eigenvalues[i].max(0.0);
        let v = e.eigenvectors.column(i);
        out += l * v * v.transpose();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn element() -> (MembraneElement, Vec<Point3>) {
        let uv = [
            Point2::new(0.0, 0.0),
            Point2::new(0.02, 0.001),
            Point2::new(0.004, 0.018),
        ];
        let e = MembraneElement::new([0, 1, 2], uv).unwrap();
        let x = vec![
            Point3::new(0.001, -0.002, 0.003),
            Point3::new(0.023, 0.0, -0.004),
            Point3::new(0.002, 0.015, 0.006),
        ];
        (e, x)
    }

    fn stiffness() -> MembraneStiffness {
        MembraneStiffness::new(500.0, 0.3, 150.0)
    }

    #[test]
    fn rest_and_rigid_motion_have_zero_energy() {
        let (e, _) = element();
        let rot = nalgebra::Rotation3::from_euler_angles(0.3, -0.7, 1.1);
        let uv = [
            Point2::new(0.0, 0.0),
            Point2::new(0.02, 0.001),
            Point2::new(0.004, 0.018),
        ];
        let x: Vec<Point3> = uv
            .iter()
            .map(|p| rot * Point3::new(p.x, p.y, 0.0) + Vector3::new(1.0, 2.0, 3.0))
            .collect();
        assert!(e.energy(&x, &stiffness()) < 1e-20);
    }

    #[test]
    fn gradient_matches_finite_differences_of_energy() {
        let (e, x) = element();
        let c = stiffness();
        let mut grad = vec![Vector3::zeros(); 3];
        e.add_gradient(&x, &c, &mut grad);
        let h = 1e-7;
        for v in 0..3 {
            for d in 0..3 {
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[v][d] += h;
                xm[v][d] -= h;
                let fd = (e.energy(&xp, &c) - e.energy(&xm, &c)) / (2.0 * h);
                assert!(
                    (fd - grad[v][d]).abs() < 1e-6 * (1.0 + grad[v][d].abs()),
                    "{fd} vs {}",
                    grad[v][d]
                );
            }
        }
    }

    #[test]
    fn hessian_matches_finite_differences_of_gradient() {
        let (e, x) = element();
        let c = stiffness();
        let blocks = e.hessian_blocks(&x, &c, false);
        let index = |a: usize, b: usize| (block_index(a.min(b), a.max(b)), a > b);
        let h = 1e-7;
        for b in 0..3 {
            for d in 0..3 {
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[b][d] += h;
                xm[b][d] -= h;
                let (mut gp, mut gm) = (vec![Vector3::zeros(); 3], vec![Vector3::zeros(); 3]);
                e.add_gradient(&xp, &c, &mut gp);
                e.add_gradient(&xm, &c, &mut gm);
                for a in 0..3 {
                    let (k, transposed) = index(a, b);
                    let block = if transposed {
                        blocks[k].transpose()
                    } else {
                        blocks[k]
                    };
                    let fd = (gp[a] - gm[a]) / (2.0 * h);
                    for r in 0..3 {
                        assert!((fd[r] - block[(r, d)]).abs() < 1e-4 * (1.0 + block[(r, d)].abs()));
                    }
                }
            }
        }
    }

    #[test]
    fn projected_hessian_is_positive_semidefinite_under_compression() {
        let (e, mut x) = element();
        for p in x.iter_mut() {
            p.coords *= 0.7; // strongly compressed
        }
        let b = e.hessian_blocks(&x, &stiffness(), true);
        let mut k = nalgebra::DMatrix::<Real>::zeros(9, 9);
        let pairs = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];
        for (m, &(i, j)) in pairs.iter().enumerate() {
            k.view_mut((3 * i, 3 * j), (3, 3)).copy_from(&b[m]);
            k.view_mut((3 * j, 3 * i), (3, 3))
                .copy_from(&b[m].transpose());
        }
        let min = k.symmetric_eigen().eigenvalues.min();
        assert!(min > -1e-9, "min eigenvalue {min}");
        let exact = e.hessian_blocks(&x, &stiffness(), false);
        assert!(exact.iter().zip(&b).any(|(a, p)| (a - p).norm() > 1e-6));
    }

    #[test]
    fn uniaxial_stretch_gives_the_stiffness() {
        // Stretch along u by a small strain ε with v free to contract: the
        // energy per area is ½ Y ε² to first order.
        let uv = [
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 0.0),
            Point2::new(0.0, 1.0),
        ];
        let e = MembraneElement::new([0, 1, 2], uv).unwrap();
        let (y, nu) = (500.0, 0.3);
        let c = MembraneStiffness::new(y, nu, y / (2.0 * (1.0 + nu)));
        let eps = 1e-4;
        let x = vec![
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0 + eps, 0.0, 0.0),
            Point3::new(0.0, 1.0 - nu * eps, 0.0),
        ];
        let energy = e.energy(&x, &c) / e.rest_area_m2;
        assert!(
            (energy / (0.5 * y * eps * eps) - 1.0).abs() < 1e-3,
            "{energy}"
        );
    }
}
