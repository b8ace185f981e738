//! A smooth complex function of one real variable as piecewise Chebyshev
//! interpolants, built adaptively: the layered kernel along the lifted
//! path, which varies on the scale of its poles' and branch points'
//! distances from the path (γk/2 + δ), far more slowly than the J_0(kr)
//! it is integrated against (period 2π/r). Evaluating the kernel at the
//! interpolant's points and J_0 at every quadrature node replaces a kernel
//! evaluation per node by one per many.
//!
//! **Method**: each piece [a, b] holds the degree-(N−1) interpolant
//! through the N Chebyshev points of the first kind (no end points, so the
//! function is never asked for at a piece's ends), as Chebyshev
//! coefficients (Trefethen, *Approximation Theory and Approximation
//! Practice*, ch. 3 and 8: for a function analytic in the Bernstein ellipse
//! of parameter ϱ the coefficients fall as ϱ^{−n}). A piece is accepted
//! when its last two coefficients are within `tol` of the largest value of
//! the function on the first pass; otherwise it is halved, down to
//! `min_width`. Evaluation is Clenshaw's recurrence.

use num_complex::Complex64;

/// Chebyshev points per piece.
pub const POINTS: usize = 16;

/// Most halvings of one starting piece.
const MAX_DEPTH: u32 = 24;

/// The Chebyshev points of the first kind, cos(π(j + ½)/N), and the
/// discrete cosine transform's cos(π m (j + ½)/N), computed once (the
/// same expressions as before they were tabulated, so the same values).
fn cosine_table() -> &'static ([f64; POINTS], [[f64; POINTS]; POINTS]) {
    static TABLE: std::sync::OnceLock<([f64; POINTS], [[f64; POINTS]; POINTS])> =
        std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        let n = POINTS as f64;
        let mut nodes = [0.0; POINTS];
        let mut cosines = [[0.0; POINTS]; POINTS];
        for j in 0..POINTS {
            nodes[j] = (std::f64::consts::PI * (j as f64 + 0.5) / n).cos();
            for (m, row) in cosines.iter_mut().enumerate() {
                row[j] = (std::f64::consts::PI * m as f64 * (j as f64 + 0.5) / n).cos();
            }
        }
        (nodes, cosines)
    })
}

/// One piece: [a, b] and the Chebyshev coefficients on it.
#[derive(Debug, Clone)]
struct Piece {
    a: f64,
    b: f64,
    c: [Complex64; POINTS],
}

impl Piece {
    /// The interpolant of `f` on [a, b], and the largest |f| seen.
    fn fit(f: &mut impl FnMut(f64) -> Complex64, a: f64, b: f64) -> (Self, f64) {
        let (nodes, cosines) = cosine_table();
        let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
        let mut v = [Complex64::new(0.0, 0.0); POINTS];
        let mut largest: f64 = 0.0;
        for (vj, x) in v.iter_mut().zip(nodes) {
            *vj = f(mid + half * x);
            largest = largest.max(vj.norm());
        }
        let mut c = [Complex64::new(0.0, 0.0); POINTS];
        for (cm, row) in c.iter_mut().zip(cosines) {
            let mut s = Complex64::new(0.0, 0.0);
            for (vj, cos) in v.iter().zip(row) {
                s += vj * cos;
            }
            *cm = s * (2.0 / POINTS as f64);
        }
        c[0] *= 0.5;
        (Piece { a, b, c }, largest)
    }

    /// The size of the last two coefficients.
    fn tail(&self) -> f64 {
        self.c[POINTS - 1].norm() + self.c[POINTS - 2].norm()
    }

    /// The interpolant at t (Clenshaw).
    fn at(&self, t: f64) -> Complex64 {
        let x = (2.0 * t - self.a - self.b) / (self.b - self.a);
        let (mut b1, mut b2) = (Complex64::new(0.0, 0.0), Complex64::new(0.0, 0.0));
        for &ck in self.c[1..].iter().rev() {
            let b0 = ck + b1 * (2.0 * x) - b2;
            b2 = b1;
            b1 = b0;
        }
        self.c[0] + b1 * x - b2
    }
}

/// A piecewise Chebyshev interpolant from the first break to the last.
#[derive(Debug, Clone)]
pub struct Interpolant {
    pieces: Vec<Piece>,
    /// Function evaluations used.
    pub evaluations: usize,
}

impl Interpolant {
    /// Fit `f` on the pieces between consecutive `breaks` (increasing),
    /// halving each until its tail is within `tol` of the largest |f| on
    /// the first pass, or it is narrower than `min_width`.
    pub fn new(f: impl FnMut(f64) -> Complex64, breaks: &[f64], tol: f64, min_width: f64) -> Self {
        let spans: Vec<(f64, f64)> = breaks.windows(2).map(|w| (w[0], w[1])).collect();
        Self::on_spans(f, &spans, 0.0, tol, min_width)
    }

    /// Fit `f` on the given spans (increasing, not overlapping, gaps
    /// allowed), halving each until its tail is within `tol` of the
    /// largest |f| on the first pass or of `scale`, whichever is larger (the
    /// size of the function where it is not interpolated), or it is
    /// narrower than `min_width`. [`Self::get`] is `None` in the gaps.
    pub fn on_spans(
        mut f: impl FnMut(f64) -> Complex64,
        spans: &[(f64, f64)],
        scale: f64,
        tol: f64,
        min_width: f64,
    ) -> Self {
        let mut evaluations = 0;
        let mut first = Vec::with_capacity(spans.len());
        let mut scale = scale;
        for &(a, b) in spans {
            let (p, largest) = Piece::fit(&mut f, a, b);
            evaluations += POINTS;
            scale = scale.max(largest);
            first.push(p);
        }
        let limit = tol * scale;
        let mut pieces = Vec::with_capacity(first.len());
        for p in first {
            refine(
                &mut f,
                p,
                limit,
                min_width,
                0,
                &mut pieces,
                &mut evaluations,
            );
        }
        Interpolant {
            pieces,
            evaluations,
        }
    }

    /// The interpolant at t, for t increasing from call to call (`hint`
    /// keeps the piece last used; any t works, the search is then longer).
    pub fn at(&self, t: f64, hint: &mut usize) -> Complex64 {
        let i = self.piece(t, hint);
        self.pieces[i].at(t)
    }

    /// The interpolant at t if t lies on one of its pieces, else `None`
    /// (t in a gap between the spans of [`Self::on_spans`], or outside
    /// them); `hint` as for [`Self::at`].
    pub fn get(&self, t: f64, hint: &mut usize) -> Option<Complex64> {
        if self.pieces.is_empty() {
            return None;
        }
        let p = &self.pieces[self.piece(t, hint)];
        (p.a <= t && t <= p.b).then(|| p.at(t))
    }

    /// The piece nearest t from `hint` on (moved to it).
    fn piece(&self, t: f64, hint: &mut usize) -> usize {
        let n = self.pieces.len();
        let mut i = (*hint).min(n - 1);
        while i + 1 < n && t > self.pieces[i].b {
            i += 1;
        }
        while i > 0 && t < self.pieces[i].a {
            i -= 1;
        }
        *hint = i;
        i
    }
}

/// Accept `p` or halve it (depth-first, so `out` stays in order).
fn refine(
    f: &mut impl FnMut(f64) -> Complex64,
    p: Piece,
    limit: f64,
    min_width: f64,
    depth: u32,
    out: &mut Vec<Piece>,
    evaluations: &mut usize,
) {
    if p.tail() <= limit || p.b - p.a <= min_width || depth >= MAX_DEPTH {
        out.push(p);
        return;
    }
    let mid = 0.5 * (p.a + p.b);
    for (a, b) in [(p.a, mid), (mid, p.b)] {
        let (q, _) = Piece::fit(f, a, b);
        *evaluations += POINTS;
        refine(f, q, limit, min_width, depth + 1, out, evaluations);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A function with a pole 0.01 from the axis (a modal pole seen from
    /// the lifted path) and an oscillation: the interpolant is within
    /// 1e-9 of its largest value everywhere, refined only near the pole.
    #[test]
    fn interpolant_is_accurate_and_refines_only_where_needed() {
        let pole = Complex64::new(3.0, -0.01);
        let f = |t: f64| 1.0 / (Complex64::new(t, 0.0) - pole) + Complex64::from_polar(1.0, t);
        let breaks: Vec<f64> = (0..=10).map(|i| i as f64).collect();
        let it = Interpolant::new(f, &breaks, 1e-12, 1e-9);
        let largest = 100.0;
        let mut hint = 0;
        let mut worst: f64 = 0.0;
        for j in 0..=10_000 {
            let t = j as f64 * 1e-3;
            worst = worst.max((it.at(t, &mut hint) - f(t)).norm());
        }
        assert!(worst < 1e-9 * largest, "{worst}");
        // Far fewer than a uniform grid fine enough for the pole (1e-3 apart).
        assert!(it.evaluations < 1200, "{}", it.evaluations);
        let near: usize = it.pieces.iter().filter(|p| p.b > 2.0 && p.a < 4.0).count();
        assert!(near > it.pieces.len() / 2, "refined near the pole");
    }
}
