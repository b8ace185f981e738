//! The P-SV layer system of a layered ground: the matrix that continuity
//! of (u_x, u_z, σ_zz, σ_xz) at every interface and the free surface give
//! (`place_states`, shared by the real secular determinant of
//! [`super::dispersion`] and the complex wave field of [`super::field`]),
//! and the complex system loaded by a unit point force, solved by banded
//! Gaussian elimination (a global-matrix formulation after Knopoff 1964,
//! BSSA 54, 431-438).

use std::ops::Neg;

use num_complex::Complex64;

use super::LayeredGround;
use crate::model::ground::Ground;
use crate::model::principal_sqrt;

/// Per-material constants with complex speeds c(1 + iγ) (moduli μ(1 + iγ)²),
/// or, for constant Q, c_p a_p(ω) and c_s a_s(ω) (modulus μ a_s(ω)²:
/// [`Ground::speed_factors`]).
pub(super) struct LossyMedium {
    pub(super) rho: f64,
    pub(super) mu: Complex64,
    pub(super) kp2_over_w2: Complex64,
    pub(super) ks2_over_w2: Complex64,
}

impl LossyMedium {
    pub(super) fn of(g: &Ground, omega: f64) -> Self {
        let (dp, d) = g.speed_factors(omega);
        let (cp, cs) = (g.longitudinal_speed() * dp, g.shear_speed() * d);
        LossyMedium {
            rho: g.density_kg_m3(),
            mu: g.shear_modulus_pa() * d * d,
            kp2_over_w2: 1.0 / (cp * cp),
            ks2_over_w2: 1.0 / (cs * cs),
        }
    }
}

/// |νh|² below which sinh(νz)/ν is taken as its limit z: the next term,
/// (νz)²/6, is then below 2e-17 relative, under f64's epsilon (a bound).
const SINH_LIMIT: f64 = 1e-16;

/// A well-conditioned basis of solutions of f″ = ν²f in a layer of
/// thickness h, with slopes, for complex ν² (Re ν ≥ 0): cosh(νz) and
/// sinh(νz)/ν where |νh| < 1 (distinct even as ν → 0), else e^{−νz} and
/// e^{−ν(h−z)}, each at most 1 in size at both faces (distinct, and free of
/// the huge and tiny numbers that make the cosh/sinh pair ill-conditioned
/// for thick evanescent layers). Returned as (value, slope) of both
/// functions at the top face z = 0 and at the bottom face z = h.
fn lossy_basis(nu2: Complex64, h: f64) -> [[(Complex64, Complex64); 2]; 2] {
    let nu = principal_sqrt(nu2);
    let nh2 = (nu * h).norm_sqr();
    if nh2 < 1.0 {
        let at = |z: f64| {
            let c = (nu * z).cosh();
            let s = if nh2 < SINH_LIMIT {
                Complex64::new(z, 0.0)
            } else {
                (nu * z).sinh() / nu
            };
            [(c, nu2 * s), (s, c)]
        };
        [at(0.0), at(h)]
    } else {
        let decay = (-nu * h).exp();
        let one = Complex64::new(1.0, 0.0);
        // e^{−νz} and e^{−ν(h−z)} at z = 0 and z = h.
        [
            [(one, -nu), (decay, nu * decay)],
            [(decay, -nu * decay), (one, nu)],
        ]
    }
}

/// The layer system of the surface kernel at one frequency: the media with
/// ω folded in, and the matrix and right-hand side, reused from one
/// wavenumber to the next. Unknowns: four amplitudes per layer (P and S,
/// each on the two-function basis of [`lossy_basis`]) and two in the half
/// space (the decaying P and S); rows: the free surface (σ_zz, σ_xz), then
/// continuity of (u_x, u_z, σ_zz, σ_xz) at each interface.
pub(super) struct SurfaceSystem {
    layers: Vec<(LossyMedium, f64)>,
    half_space: LossyMedium,
    mu_ref: f64,
    w2: f64,
    n: usize,
    a: Vec<Complex64>,
    b: Vec<Complex64>,
}

impl SurfaceSystem {
    pub(super) fn new(g: &LayeredGround, omega: f64) -> Self {
        let n = 4 * g.layers.len() + 2;
        SurfaceSystem {
            layers: g
                .layers
                .iter()
                .map(|l| (LossyMedium::of(&l.material, omega), l.thickness_m))
                .collect(),
            half_space: LossyMedium::of(&g.half_space, omega),
            mu_ref: g.half_space.shear_modulus_pa(),
            w2: omega * omega,
            n,
            a: vec![Complex64::new(0.0, 0.0); n * n],
            b: vec![Complex64::new(0.0, 0.0); n],
        }
    }

    /// The state (u_x, u_z, σ_zz/μ_ref, σ_xz/μ_ref) of a P (φ) basis
    /// function with value f and slope f′, and of an S (Ψ) one.
    fn states(
        &self,
        m: &LossyMedium,
        k: Complex64,
        p: [(Complex64, Complex64); 2],
        s: [(Complex64, Complex64); 2],
    ) -> [[Complex64; 4]; 4] {
        let inv_mu = 1.0 / self.mu_ref;
        let two_mu_k = 2.0 * m.mu * k * inv_mu;
        let p_zz = (2.0 * m.mu * k * k - m.rho * self.w2) * inv_mu;
        let s_xz = m.mu * (2.0 * k * k - m.ks2_over_w2 * self.w2) * inv_mu;
        let phi = |(f, fp): (Complex64, Complex64)| [k * f, fp, p_zz * f, two_mu_k * fp];
        let psi = |(g, gp): (Complex64, Complex64)| [gp, k * g, two_mu_k * gp, s_xz * g];
        [phi(p[0]), phi(p[1]), psi(s[0]), psi(s[1])]
    }

    /// K(k) at one wavenumber (the system rebuilt and solved in place).
    pub(super) fn kernel(&mut self, k: Complex64) -> Complex64 {
        #[cfg(test)]
        super::tests::KERNEL_CALLS.with(|c| c.set(c.get() + 1));
        let n = self.n;
        self.a
            .iter_mut()
            .for_each(|v| *v = Complex64::new(0.0, 0.0));
        self.b
            .iter_mut()
            .for_each(|v| *v = Complex64::new(0.0, 0.0));
        let k2 = k * k;
        // u_z at the surface = Σ weight · amplitude over the top material's columns.
        let mut top_w = [(0usize, Complex64::new(0.0, 0.0)); 4];
        let mut n_top = 0;
        let m = &self.half_space;
        let (np, ns) = (
            principal_sqrt(k2 - m.kp2_over_w2 * self.w2),
            principal_sqrt(k2 - m.ks2_over_w2 * self.w2),
        );
        let one = Complex64::new(1.0, 0.0);
        let zero = (Complex64::new(0.0, 0.0), Complex64::new(0.0, 0.0));
        let st = self.states(m, k, [(one, -np), zero], [(one, -ns), zero]);
        let below = [st[0], st[2]];
        let mut a = std::mem::take(&mut self.a);
        place_states(
            &mut a,
            n,
            self.layers.len(),
            |l| {
                let (m, h) = &self.layers[l];
                let (bp, bs) = (
                    lossy_basis(k2 - m.kp2_over_w2 * self.w2, *h),
                    lossy_basis(k2 - m.ks2_over_w2 * self.w2, *h),
                );
                [
                    self.states(m, k, bp[0], bs[0]),
                    self.states(m, k, bp[1], bs[1]),
                ]
            },
            below,
            |column, st| {
                top_w[n_top] = (column, st[1]);
                n_top += 1;
            },
        );
        self.a = a;
        // Surface traction of a unit point force, Hankel-transformed (1/(2π)),
        // with the sign convention of `lamb` (whose far field is Eq 11's).
        self.b[0] = Complex64::new(1.0 / (2.0 * std::f64::consts::PI * self.mu_ref), 0.0);
        solve_in_place(&mut self.a, &mut self.b, n);
        top_w[..n_top].iter().map(|&(j, w)| w * self.b[j]).sum()
    }
}

/// Place the states of the layer system's basis functions in its matrix
/// a (n × n, row-major, n = 4L + 2 for L layers; entries not written are
/// left as they are, zero): the P-SV layer matrix, written once for the
/// real secular determinant and the complex wave field.
///
/// Rows: 0-1 the free surface (σ_zz, σ_xz of the top material at z = 0),
/// then four per interface i: state(layer i, bottom) − state(below, top)
/// = 0. Columns: four per layer (P and S, each on two basis functions),
/// then two for the half space (its decaying P and S). A state is
/// (u_x, u_z, σ_zz/μ_ref, σ_xz/μ_ref). `layer_states(l)` gives layer l's
/// four states at its top face and at its bottom face, `below` the half
/// space's two at its top; `surface(column, state)` is told each state
/// that enters the free-surface rows.
pub(super) fn place_states<T: Copy + Neg<Output = T>>(
    a: &mut [T],
    n: usize,
    layers: usize,
    mut layer_states: impl FnMut(usize) -> [[[T; 4]; 4]; 2],
    below: [[T; 4]; 2],
    mut surface: impl FnMut(usize, &[T; 4]),
) {
    let interface_row = |i: usize| 2 + 4 * i;
    // The states of the material whose top face is at interface l − 1
    // (l = 0: the free surface), in its columns from `col`.
    let mut place_top = |a: &mut [T], l: usize, col: usize, states: &[[T; 4]]| {
        for (j, st) in states.iter().enumerate() {
            if l == 0 {
                a[col + j] = st[2];
                a[n + col + j] = st[3];
                surface(col + j, st);
            } else {
                let r = interface_row(l - 1);
                for (i, v) in st.iter().enumerate() {
                    a[(r + i) * n + col + j] = -*v;
                }
            }
        }
    };
    for l in 0..layers {
        let [top, bottom] = layer_states(l);
        let col = 4 * l;
        place_top(a, l, col, &top);
        let r = interface_row(l);
        for (j, st) in bottom.iter().enumerate() {
            for (i, v) in st.iter().enumerate() {
                a[(r + i) * n + col + j] = *v;
            }
        }
    }
    place_top(a, layers, 4 * layers, &below);
}

/// Solve a x = b (complex, n × n, row-major) by Gaussian elimination with
/// partial pivoting, x replacing b; a singular system gives zeros. Rows
/// are eliminated only as far as the pivot row has entries (the layer
/// system is banded: each row touches two adjacent layers).
pub(super) fn solve_in_place(a: &mut [Complex64], b: &mut [Complex64], n: usize) {
    let zero = Complex64::new(0.0, 0.0);
    for c in 0..n {
        let p = (c..n)
            .max_by(|&i, &j| a[i * n + c].l1_norm().total_cmp(&a[j * n + c].l1_norm()))
            .unwrap_or(c);
        if a[p * n + c].l1_norm() == 0.0 {
            b.iter_mut().for_each(|v| *v = zero);
            return;
        }
        if p != c {
            for j in c..n {
                a.swap(c * n + j, p * n + j);
            }
            b.swap(c, p);
        }
        let end = (c..n)
            .rev()
            .find(|&j| a[c * n + j] != zero)
            .map_or(c + 1, |j| j + 1);
        let inv_piv = 1.0 / a[c * n + c];
        for i in c + 1..n {
            if a[i * n + c] == zero {
                continue;
            }
            let f = a[i * n + c] * inv_piv;
            for j in c..end {
                let v = a[c * n + j];
                a[i * n + j] -= f * v;
            }
            let v = b[c];
            b[i] -= f * v;
        }
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for j in i + 1..n {
            s -= a[i * n + j] * b[j];
        }
        b[i] = s / a[i * n + i];
    }
}
