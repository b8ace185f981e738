//! The P-SV layer system of a layered ground: the matrix that continuity
//! of (u_x, u_z, σ_zz, σ_xz) at every interface and the free surface give
//! (`place_states`, shared by the real secular determinant of
//! [`super::dispersion`] and the complex wave field of [`super::field`]),
//! and the complex system loaded by a unit point force (a global-matrix
//! formulation after Knopoff 1964, BSSA 54, 431-438), solved by Gaussian
//! elimination block by block from the half space up (only the top
//! layer's amplitudes are solved for; `SurfaceSystem::kernel`).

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
        // cosh(νh) and sinh(νh) from one real e^x − 1 and one sin, cos
        // (|x| < 1 here: sinh x = (E + E/(E + 1))/2 and
        // cosh x = 1 + E²/(2(E + 1)), E = e^x − 1, both free of
        // cancellation); at z = 0 they are 1 and 0.
        let x = nu * h;
        let em1 = x.re.exp_m1();
        let q = em1 / (em1 + 1.0);
        let (sa, ca) = (0.5 * (em1 + q), 1.0 + 0.5 * em1 * q);
        let (sb, cb) = x.im.sin_cos();
        let c = Complex64::new(ca * cb, sa * sb);
        let s = if nh2 < SINH_LIMIT {
            Complex64::new(h, 0.0)
        } else {
            Complex64::new(sa * cb, ca * sb) * recip(nu)
        };
        let (one, zero) = (Complex64::new(1.0, 0.0), Complex64::new(0.0, 0.0));
        [[(one, zero), (zero, one)], [(c, nu2 * s), (s, c)]]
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

/// 1/z with one division (z neither tiny nor huge: the pivots and
/// wavenumbers of the layer system).
#[inline]
fn recip(z: Complex64) -> Complex64 {
    let inv = 1.0 / z.norm_sqr();
    Complex64::new(z.re * inv, -z.im * inv)
}

/// A medium's constants in the states of its basis functions at one k
/// ([`SurfaceSystem::states`]): k, 2μk/μ_ref, (2μk² − ρω²)/μ_ref and
/// μ(2k² − k_s²)/μ_ref.
struct StateConstants {
    k: Complex64,
    two_mu_k: Complex64,
    p_zz: Complex64,
    s_xz: Complex64,
}

/// The layer system of the surface kernel at one frequency: the media with
/// ω folded in, reused from one wavenumber to the next. Unknowns: four amplitudes per layer (P and S,
/// each on the two-function basis of [`lossy_basis`]) and two in the half
/// space (the decaying P and S); rows: the free surface (σ_zz, σ_xz), then
/// continuity of (u_x, u_z, σ_zz, σ_xz) at each interface.
pub(super) struct SurfaceSystem {
    layers: Vec<(LossyMedium, f64)>,
    half_space: LossyMedium,
    mu_ref: f64,
    w2: f64,
}

impl SurfaceSystem {
    pub(super) fn new(g: &LayeredGround, omega: f64) -> Self {
        SurfaceSystem {
            layers: g
                .layers
                .iter()
                .map(|l| (LossyMedium::of(&l.material, omega), l.thickness_m))
                .collect(),
            half_space: LossyMedium::of(&g.half_space, omega),
            mu_ref: g.half_space.shear_modulus_pa(),
            w2: omega * omega,
        }
    }

    /// The state (u_x, u_z, σ_zz/μ_ref, σ_xz/μ_ref) of a P (φ) basis
    /// function with value f and slope f′, and of an S (Ψ) one, with the
    /// medium's constants at k (`StateConstants`).
    fn states(
        c: &StateConstants,
        p: [(Complex64, Complex64); 2],
        s: [(Complex64, Complex64); 2],
    ) -> [[Complex64; 4]; 4] {
        let phi = |(f, fp): (Complex64, Complex64)| [c.k * f, fp, c.p_zz * f, c.two_mu_k * fp];
        let psi = |(g, gp): (Complex64, Complex64)| [gp, c.k * g, c.two_mu_k * gp, c.s_xz * g];
        [phi(p[0]), phi(p[1]), psi(s[0]), psi(s[1])]
    }

    /// The constants of [`Self::states`] for medium m at k.
    fn state_constants(&self, m: &LossyMedium, k: Complex64, k2: Complex64) -> StateConstants {
        let inv_mu = 1.0 / self.mu_ref;
        let mu = m.mu * inv_mu;
        StateConstants {
            k,
            two_mu_k: 2.0 * mu * k,
            p_zz: 2.0 * mu * k2 - m.rho * self.w2 * inv_mu,
            s_xz: mu * (2.0 * k2 - m.ks2_over_w2 * self.w2),
        }
    }

    /// The states of layer l's four basis functions at its top face and at
    /// its bottom face.
    fn layer_states(&self, l: usize, k: Complex64) -> [[[Complex64; 4]; 4]; 2] {
        let k2 = k * k;
        let (m, h) = &self.layers[l];
        let (bp, bs) = (
            lossy_basis(k2 - m.kp2_over_w2 * self.w2, *h),
            lossy_basis(k2 - m.ks2_over_w2 * self.w2, *h),
        );
        let c = self.state_constants(m, k, k2);
        [
            Self::states(&c, bp[0], bs[0]),
            Self::states(&c, bp[1], bs[1]),
        ]
    }

    /// The states of the half space's decaying P and S at its top face.
    fn half_space_states(&self, k: Complex64) -> [[Complex64; 4]; 2] {
        let k2 = k * k;
        let m = &self.half_space;
        let (np, ns) = (
            principal_sqrt(k2 - m.kp2_over_w2 * self.w2),
            principal_sqrt(k2 - m.ks2_over_w2 * self.w2),
        );
        let c = self.state_constants(m, k, k2);
        // φ = e^{−ν_p z} (f = 1, f′ = −ν_p), Ψ = e^{−ν_s z}.
        [
            [c.k, -np, c.p_zz, -c.two_mu_k * np],
            [-ns, c.k, -c.two_mu_k * ns, c.s_xz],
        ]
    }

    /// Surface traction of a unit point force, Hankel-transformed (1/(2π)),
    /// with the sign convention of `lamb` (whose far field is Eq 11's).
    fn load(&self) -> Complex64 {
        Complex64::new(1.0 / (2.0 * std::f64::consts::PI * self.mu_ref), 0.0)
    }

    /// K(k) at one wavenumber: the global matrix of [`place_states`]
    /// eliminated block by block from the half space up (Gaussian
    /// elimination with partial pivoting within each block, the same
    /// equations as `kernel_global`). The half space's two
    /// amplitudes, eliminated from the four continuity equations at the
    /// last interface, leave two equations on the last layer's four
    /// amplitudes; those and the four at the interface above, the layer's
    /// amplitudes eliminated, leave two on the layer above; at the top, the
    /// two free-surface equations close a 4 × 4 system for the top layer's
    /// amplitudes, and u_z follows from them. Only the top layer's
    /// amplitudes are solved for (no back substitution through the
    /// layers, no n × n matrix to clear): on the three-layer profile 1.4
    /// times faster per evaluation than the banded elimination of the
    /// whole matrix (0.83-1.24 µs against 1.17-1.73 µs, measured side by
    /// side 2026-12-18 on the loaded 2-core machine, the layers' states
    /// included), the same to 2e-11 (tested).
    pub(super) fn kernel(&mut self, k: Complex64) -> Complex64 {
        #[cfg(test)]
        super::tests::KERNEL_CALLS.with(|c| c.set(c.get() + 1));
        let zero = Complex64::new(0.0, 0.0);
        let below = self.half_space_states(k);
        let Some(last) = self.layers.len().checked_sub(1) else {
            // The half space alone: σ_zz = load, σ_xz = 0 on its two amplitudes.
            let mut m = Block::<2, 3>::zero();
            for (j, st) in below.iter().enumerate() {
                m.set(0, j, st[2]);
                m.set(1, j, st[3]);
            }
            m.set(0, 2, self.load());
            return match solve_small(&mut m) {
                Some(x) => below[0][1] * x[0] + below[1][1] * x[1],
                None => zero,
            };
        };
        // Continuity at the last interface, unknowns (half space's 2 | last
        // layer's 4): the half space's eliminated, two equations remain.
        let [mut top, bottom] = self.layer_states(last, k);
        let mut m = Block::<4, 6>::zero();
        for i in 0..4 {
            m.set(i, 0, -below[0][i]);
            m.set(i, 1, -below[1][i]);
            for (j, st) in bottom.iter().enumerate() {
                m.set(i, 2 + j, st[i]);
            }
        }
        if !eliminate::<4, 6, 2>(&mut m) {
            return zero;
        }
        let mut c = Block::<2, 4>::zero();
        for r in 0..2 {
            c.re[r].copy_from_slice(&m.re[2 + r][2..]);
            c.im[r].copy_from_slice(&m.im[2 + r][2..]);
        }
        normalise_rows(&mut c);
        for l in (0..last).rev() {
            // Continuity at the bottom of layer l and the two equations on
            // layer l + 1, unknowns (layer l + 1's 4 | layer l's 4).
            let [top_l, bottom_l] = self.layer_states(l, k);
            let mut m = Block::<6, 8>::zero();
            for i in 0..4 {
                for j in 0..4 {
                    m.set(i, j, -top[j][i]);
                    m.set(i, 4 + j, bottom_l[j][i]);
                }
            }
            for r in 0..2 {
                m.re[4 + r][..4].copy_from_slice(&c.re[r]);
                m.im[4 + r][..4].copy_from_slice(&c.im[r]);
            }
            if !eliminate::<6, 8, 4>(&mut m) {
                return zero;
            }
            for r in 0..2 {
                c.re[r].copy_from_slice(&m.re[4 + r][4..]);
                c.im[r].copy_from_slice(&m.im[4 + r][4..]);
            }
            normalise_rows(&mut c);
            top = top_l;
        }
        // The free surface (σ_zz = load, σ_xz = 0) and the two equations on
        // the top layer.
        let mut m = Block::<4, 5>::zero();
        for (j, st) in top.iter().enumerate() {
            m.set(0, j, st[2]);
            m.set(1, j, st[3]);
        }
        for r in 0..2 {
            m.re[2 + r][..4].copy_from_slice(&c.re[r]);
            m.im[2 + r][..4].copy_from_slice(&c.im[r]);
        }
        m.set(0, 4, self.load());
        match solve_small(&mut m) {
            Some(x) => (0..4).map(|j| top[j][1] * x[j]).sum(),
            None => zero,
        }
    }

    /// K(k) at one wavenumber by banded Gaussian elimination of the whole
    /// layer matrix of [`place_states`] (the system rebuilt and solved in
    /// place): the oracle of `kernel`.
    #[cfg(test)]
    pub(super) fn kernel_global(&self, k: Complex64) -> Complex64 {
        let n = 4 * self.layers.len() + 2;
        let mut a = vec![Complex64::new(0.0, 0.0); n * n];
        let mut b = vec![Complex64::new(0.0, 0.0); n];
        // u_z at the surface = Σ weight · amplitude over the top material's columns.
        let mut top_w = [(0usize, Complex64::new(0.0, 0.0)); 4];
        let mut n_top = 0;
        place_states(
            &mut a,
            n,
            self.layers.len(),
            |l| self.layer_states(l, k),
            self.half_space_states(k),
            |column, st| {
                top_w[n_top] = (column, st[1]);
                n_top += 1;
            },
        );
        b[0] = self.load();
        solve_in_place(&mut a, &mut b, n);
        top_w[..n_top].iter().map(|&(j, w)| w * b[j]).sum()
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

/// A small complex matrix of R rows and C columns, its real and
/// imaginary parts apart (so that a row's update in [`eliminate`] is a
/// run of like products the compiler can pack: the same products, in the
/// same order, as `Complex64`'s).
struct Block<const R: usize, const C: usize> {
    re: [[f64; C]; R],
    im: [[f64; C]; R],
}

impl<const R: usize, const C: usize> Block<R, C> {
    fn zero() -> Self {
        Block {
            re: [[0.0; C]; R],
            im: [[0.0; C]; R],
        }
    }

    #[inline]
    fn set(&mut self, i: usize, j: usize, z: Complex64) {
        self.re[i][j] = z.re;
        self.im[i][j] = z.im;
    }

    #[inline]
    fn get(&self, i: usize, j: usize) -> Complex64 {
        Complex64::new(self.re[i][j], self.im[i][j])
    }
}

/// Gaussian elimination with partial pivoting (the largest |re| + |im|,
/// the last of equals) of the first `P` columns of m: afterwards rows
/// `P..R` hold the equations left on the other columns (zero in the first
/// `P`). False if a pivot is exactly zero (a singular system).
#[inline(always)]
fn eliminate<const R: usize, const C: usize, const P: usize>(m: &mut Block<R, C>) -> bool {
    for c in 0..P {
        let mut p = c;
        let mut best = m.re[c][c].abs() + m.im[c][c].abs();
        for i in c + 1..R {
            let v = m.re[i][c].abs() + m.im[i][c].abs();
            if v.total_cmp(&best).is_ge() {
                p = i;
                best = v;
            }
        }
        if best == 0.0 {
            return false;
        }
        m.re.swap(c, p);
        m.im.swap(c, p);
        let inv = recip(m.get(c, c));
        let (pr, pi) = (m.re[c], m.im[c]);
        for i in c + 1..R {
            let (xr, xi) = (m.re[i][c], m.im[i][c]);
            if xr == 0.0 && xi == 0.0 {
                continue;
            }
            let (fr, fi) = (xr * inv.re - xi * inv.im, xr * inv.im + xi * inv.re);
            // The whole row: the pivot row is zero left of column c.
            for j in 0..C {
                m.re[i][j] -= fr * pr[j] - fi * pi[j];
                m.im[i][j] -= fr * pi[j] + fi * pr[j];
            }
            m.re[i][c] = 0.0;
            m.im[i][c] = 0.0;
        }
    }
    true
}

/// Solve the square system whose augmented matrix is m (R rows, R + 1
/// columns, the right-hand side last) by [`eliminate`] and back
/// substitution; `None` if it is singular.
fn solve_small<const R: usize, const C: usize>(m: &mut Block<R, C>) -> Option<[Complex64; R]> {
    debug_assert_eq!(C, R + 1);
    if !eliminate::<R, C, R>(m) {
        return None;
    }
    let mut x = [Complex64::new(0.0, 0.0); R];
    for i in (0..R).rev() {
        let mut s = m.get(i, R);
        for (j, xj) in x.iter().enumerate().skip(i + 1) {
            s -= m.get(i, j) * xj;
        }
        x[i] = s * recip(m.get(i, i));
    }
    Some(x)
}

/// Scale each row of the equations carried from layer to layer to a
/// largest entry (l1 norm) of 1, so that no product of pivots over many
/// layers overflows or underflows (the equations are unchanged).
fn normalise_rows(c: &mut Block<2, 4>) {
    for r in 0..2 {
        let s = (0..4)
            .map(|j| c.re[r][j].abs() + c.im[r][j].abs())
            .fold(0.0, f64::max);
        if s > 0.0 {
            let inv = 1.0 / s;
            for j in 0..4 {
                c.re[r][j] *= inv;
                c.im[r][j] *= inv;
            }
        }
    }
}

/// Solve a x = b (complex, n × n, row-major) by Gaussian elimination with
/// partial pivoting, x replacing b; a singular system gives zeros. Rows
/// are eliminated only as far as the pivot row has entries (the layer
/// system is banded: each row touches two adjacent layers).
#[cfg(test)]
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The block elimination of `SurfaceSystem::kernel` gives the banded
    /// elimination of the whole layer matrix (`SurfaceSystem::kernel_global`,
    /// the same equations) to 1e-9 relative, on every test profile (0 to 2
    /// layers) and five alternating layers, 0.5-200 Hz, along the lifted
    /// paths of 1-500 m and on the real axis, from k → 0 to far into the
    /// evanescent tail (k = 50 ω/c_s).
    #[test]
    fn block_elimination_equals_the_whole_matrix() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
        let mut worst: f64 = 0.0;
        let mut grounds = Vec::new();
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().and_then(|e| e.to_str()) != Some("toml") {
                continue;
            }
            if let Ok((g, _)) = crate::config::load_ground(path.to_str().unwrap()) {
                grounds.push((path.display().to_string(), g.site.layered_ground()));
            }
        }
        // Five layers, soft and stiff alternating: the block carried
        // through several layers.
        let mut five = grounds
            .iter()
            .find(|(p, _)| p.ends_with("three_layers.toml"))
            .unwrap()
            .1
            .clone();
        five.layers = [0, 1, 0, 1, 0].map(|i| five.layers[i]).to_vec();
        grounds.push(("five alternating layers".into(), five));
        let profiles = grounds.len();
        for (path, lg) in grounds {
            for f in [0.5, 7.3, 61.0, 200.0] {
                let omega = std::f64::consts::TAU * f;
                let mut sys = SurfaceSystem::new(&lg, omega);
                let ks = omega / lg.min_shear_speed();
                for delta in [0.0_f64, 1.5 / 500.0, 1.5] {
                    for j in 1..=400 {
                        let t = ks * 50.0 * (j as f64 / 400.0).powi(3);
                        let k = Complex64::new(t, delta * (1.0 - (-t / delta.max(1e-300)).exp()));
                        let (fast, slow) = (sys.kernel(k), sys.kernel_global(k));
                        let err = (fast - slow).norm() / slow.norm();
                        assert!(
                            err < 1e-9,
                            "{path}: {f} Hz, k = {k}: {fast} vs {slow} ({err:e})"
                        );
                        worst = worst.max(err);
                    }
                }
            }
        }
        eprintln!("{profiles} profiles: worst {worst:e}");
        assert!(profiles >= 5, "{profiles} profiles");
    }
}
