//! Adaptive sampling of a smooth frequency response: the full-wave Green's
//! function at fixed distance on a fine frequency grid, computed at a
//! fraction of the bins and interpolated between them, with the
//! interpolation error measured, not assumed.
//!
//! **Method**: the bins are cut into segments of 32. In each, the response
//! f(ω) is divided by its local propagation phase e^{−iωτ} (τ from the
//! phase step between the segment's first two bins), which leaves a
//! slowly varying g(ω); g is computed at both ends and the middle, the
//! quadratic through those three predicts the quarter points, and g is
//! computed there too. Where the
//! prediction is within `tol` of the computed values (relative to the
//! segment's size, or to `FLOOR` times the largest value anywhere), the
//! bins in between are filled by the quadratic through each half's three
//! points (whose error is about 1/8 of the one measured); elsewhere the
//! segment is halved and each half treated the same way, down to computing
//! every bin. Segments run in parallel.
//!
//! [`sample_smooth_high_order`] (the layered wave field's grid) first tries
//! higher orders on a whole segment whose quadratics fail: the bins every
//! 4, then every 2, each predicted by the degree-5 polynomial through the
//! nearest six known before it and, where all are within `tol`, the rest
//! filled by the degree-7 one through the nearest eight; only where both
//! fail is the segment halved as above (the bins computed reused). On the
//! three-layer profile at 100 m it computes 834 of 2001 bins against the
//! quadratics' 1120.
//!
//! Accuracy: the tests compare it with every bin computed, for the half
//! space and for layered ground, near and far (within `tol`; at the
//! wave field's tolerance of 1e-3 the worst seen is 2.3e-4).

use num_complex::Complex64;
use rayon::prelude::*;

/// Bins per initial segment.
const SEGMENT: usize = 32;

/// Values below this fraction of the largest are held to an absolute, not
/// relative, accuracy (−160 dB: far below any plot).
const FLOOR: f64 = 1e-8;

/// f(k Δω) for k = 0 … n−1, computed at enough bins that quadratic
/// interpolation between them is within `tol` (relative; see the module
/// notes).
pub fn sample_smooth(
    n: usize,
    d_omega: f64,
    tol: f64,
    f: impl Fn(f64) -> Complex64 + Sync,
) -> Vec<Complex64> {
    sample(n, d_omega, tol, FLOOR, false, f)
}

/// [`sample_smooth`] with values below `floor` times the largest (at the
/// segments' ends), not `FLOOR`, held to an absolute accuracy, and where
/// a whole segment's quadratics fail, interpolation of higher order before
/// halving (`refine_high_order`): fewer bins computed where several
/// arrivals beat (a layered field far from the source), each still tested
/// against its prediction.
pub fn sample_smooth_high_order(
    n: usize,
    d_omega: f64,
    tol: f64,
    floor: f64,
    f: impl Fn(f64) -> Complex64 + Sync,
) -> Vec<Complex64> {
    sample(n, d_omega, tol, floor, true, f)
}

fn sample(
    n: usize,
    d_omega: f64,
    tol: f64,
    floor: f64,
    high_order: bool,
    f: impl Fn(f64) -> Complex64 + Sync,
) -> Vec<Complex64> {
    if n == 0 {
        return Vec::new();
    }
    let at = |k: usize| f(d_omega * k as f64);
    crate::progress::expect(n as u64);
    let mut ends: Vec<usize> = (0..n)
        .step_by(SEGMENT)
        .chain(std::iter::once(n - 1))
        .collect();
    ends.dedup();
    let at_ends: Vec<Complex64> = ends.par_iter().map(|&k| at(k)).collect();
    let scale = at_ends.iter().map(|v| v.norm()).fold(0.0, f64::max);
    let floor = floor * scale;
    let filled: Vec<Vec<(usize, Complex64)>> = ends
        .par_windows(2)
        .zip(at_ends.par_windows(2))
        .map(|(k, v)| {
            let (lo, hi) = (k[0], k[1]);
            let mut seg = Vec::with_capacity(hi - lo);
            if hi - lo < 2 {
                return seg;
            }
            // The local delay τ from the phase step to the next bin; the
            // segment is interpolated as f·e^{iωτ}.
            let next = at(lo + 1);
            let ratio = next / v[0];
            let tau = if ratio.is_finite() {
                -ratio.arg() / d_omega
            } else {
                0.0
            };
            let turn = |k: usize| Complex64::from_polar(1.0, d_omega * k as f64 * tau);
            let g = |k: usize| at(k) * turn(k);
            let (g_lo, g_hi) = (v[0] * turn(lo), v[1] * turn(hi));
            if high_order && hi - lo == SEGMENT {
                refine_high_order(
                    &g,
                    lo,
                    g_lo,
                    g_hi,
                    next * turn(lo + 1),
                    tol,
                    floor,
                    &mut seg,
                );
            } else {
                refine(&g, lo, hi, g_lo, g_hi, None, tol, floor, &mut seg);
            }
            for (k, value) in seg.iter_mut() {
                *value /= turn(*k);
            }
            seg.push((lo + 1, next));
            crate::progress::advance((hi - lo) as u64);
            seg
        })
        .collect();
    let mut out = vec![Complex64::new(0.0, 0.0); n];
    for (&k, &v) in ends.iter().zip(&at_ends) {
        out[k] = v;
    }
    // Later entries (the exact bin after each segment's start) win.
    for (k, v) in filled.into_iter().flatten() {
        out[k] = v;
    }
    out
}

/// Quadratic through (0, a), (1/2, m), (1, b), at t ∈ [0, 1].
fn quadratic(a: Complex64, m: Complex64, b: Complex64, t: f64) -> Complex64 {
    let (l0, l1, l2) = (
        2.0 * (t - 0.5) * (t - 1.0),
        -4.0 * t * (t - 1.0),
        2.0 * t * (t - 0.5),
    );
    a * l0 + m * l1 + b * l2
}

/// Fill the bins strictly between `lo` and `hi` (values `g_lo`, `g_hi`,
/// and the middle's if already known) into `out`.
#[allow(clippy::too_many_arguments)]
fn refine(
    g: &impl Fn(usize) -> Complex64,
    lo: usize,
    hi: usize,
    g_lo: Complex64,
    g_hi: Complex64,
    g_mid: Option<Complex64>,
    tol: f64,
    floor: f64,
    out: &mut Vec<(usize, Complex64)>,
) {
    if hi - lo < 2 {
        return;
    }
    let mid = (lo + hi) / 2;
    let g_mid = g_mid.unwrap_or_else(|| g(mid));
    out.push((mid, g_mid));
    if hi - lo < 4 {
        // Two or three bins between: compute them.
        for k in (lo + 1..hi).filter(|&k| k != mid) {
            out.push((k, g(k)));
        }
        return;
    }
    let (q1, q3) = ((lo + mid) / 2, (mid + hi) / 2);
    let (g_q1, g_q3) = (g(q1), g(q3));
    let t = |k: usize| (k - lo) as f64 / (hi - lo) as f64;
    let size = [g_lo, g_mid, g_hi, g_q1, g_q3]
        .iter()
        .map(|v| v.norm())
        .fold(floor, f64::max);
    let err = (quadratic(g_lo, g_mid, g_hi, t(q1)) - g_q1)
        .norm()
        .max((quadratic(g_lo, g_mid, g_hi, t(q3)) - g_q3).norm());
    if err <= tol * size {
        out.push((q1, g_q1));
        out.push((q3, g_q3));
        // The quadratic through each half's three points. (A half's
        // quarter point need not fall on the half's exact middle bin.)
        for (a, b, ga, gb, k_m, gm) in [
            (lo, mid, g_lo, g_mid, q1, g_q1),
            (mid, hi, g_mid, g_hi, q3, g_q3),
        ] {
            for k in (a + 1..b).filter(|&k| k != k_m) {
                out.push((k, lagrange3([(a, ga), (k_m, gm), (b, gb)], k)));
            }
        }
    } else {
        // q1 and q3 are the halves' middles: reuse them.
        refine(g, lo, mid, g_lo, g_mid, Some(g_q1), tol, floor, out);
        refine(g, mid, hi, g_mid, g_hi, Some(g_q3), tol, floor, out);
    }
}

/// Points of the predictions of [`refine_high_order`] (degree 5) ...
const TEST_POINTS: usize = 6;

/// ... and of its fill (degree 7).
const FILL_POINTS: usize = 8;

/// One whole segment (`SEGMENT` bins from `lo`; g known at both ends and
/// at lo + 1) filled into `out`: first as [`refine`] tests it (the
/// quadratic through its ends and middle predicting its quarter points);
/// where that fails, the bins every 4, then every 2, are computed and
/// each predicted from the nearest `TEST_POINTS` known before it (every
/// 8, then every 4, and lo + 1); where all those predictions are within
/// tol (relative, as in `refine`), the other bins are filled from the
/// nearest `FILL_POINTS` known (a degree-7 interpolant on points twice as
/// dense as the tested degree-5 one: its error a small fraction of the
/// one measured). Where both fail, [`refine`] halves the segment as
/// before, reusing every bin already computed.
#[allow(clippy::too_many_arguments)]
fn refine_high_order(
    g: &impl Fn(usize) -> Complex64,
    lo: usize,
    g_lo: Complex64,
    g_hi: Complex64,
    g_next: Complex64,
    tol: f64,
    floor: f64,
    out: &mut Vec<(usize, Complex64)>,
) {
    let mut known = [None; SEGMENT + 1];
    known[0] = Some(g_lo);
    known[1] = Some(g_next);
    known[SEGMENT] = Some(g_hi);
    let cache = std::cell::RefCell::new(known);
    let gc = |k: usize| {
        let j = k - lo;
        if let Some(v) = cache.borrow()[j] {
            return v;
        }
        let v = g(k);
        cache.borrow_mut()[j] = Some(v);
        v
    };
    // The first test of `refine`, on the whole segment.
    let (mid, q1, q3) = (SEGMENT / 2, SEGMENT / 4, 3 * SEGMENT / 4);
    let (g_mid, g_q1, g_q3) = (gc(lo + mid), gc(lo + q1), gc(lo + q3));
    let size = [g_lo, g_mid, g_hi, g_q1, g_q3]
        .iter()
        .map(|v| v.norm())
        .fold(floor, f64::max);
    let t = |j: usize| j as f64 / SEGMENT as f64;
    let err = (quadratic(g_lo, g_mid, g_hi, t(q1)) - g_q1)
        .norm()
        .max((quadratic(g_lo, g_mid, g_hi, t(q3)) - g_q3).norm());
    if err > tol * size {
        for step in [4, 2] {
            let before = *cache.borrow();
            let new: Vec<usize> = (step..SEGMENT)
                .step_by(step)
                .filter(|&j| before[j].is_none())
                .collect();
            let mut err: f64 = 0.0;
            let mut size = floor;
            for &j in &new {
                let v = gc(lo + j);
                err = err.max((nearest_lagrange(&before, j, TEST_POINTS) - v).norm());
            }
            for v in cache.borrow().iter().flatten() {
                size = size.max(v.norm());
            }
            if err <= tol * size {
                let all = *cache.borrow();
                for (j, v) in all.iter().enumerate().take(SEGMENT).skip(1) {
                    let value = v.unwrap_or_else(|| nearest_lagrange(&all, j, FILL_POINTS));
                    out.push((lo + j, value));
                }
                return;
            }
        }
    }
    refine(
        &gc,
        lo,
        lo + SEGMENT,
        g_lo,
        g_hi,
        Some(g_mid),
        tol,
        floor,
        out,
    );
}

/// The polynomial through the `points` known values nearest bin j (of
/// `known`, indexed from the segment's start; ties to the left), at j.
fn nearest_lagrange(known: &[Option<Complex64>], j: usize, points: usize) -> Complex64 {
    let mut xs = [0usize; FILL_POINTS];
    let mut m = 0;
    // Outward from j, left first.
    for d in 1..known.len() {
        for x in [j.checked_sub(d), Some(j + d)].into_iter().flatten() {
            if m < points && known.get(x).is_some_and(|v| v.is_some()) {
                xs[m] = x;
                m += 1;
            }
        }
        if m == points {
            break;
        }
    }
    let xs = &xs[..m];
    let mut sum = Complex64::new(0.0, 0.0);
    for (i, &xi) in xs.iter().enumerate() {
        let mut l = 1.0;
        for (q, &xq) in xs.iter().enumerate() {
            if q != i {
                l *= (j as f64 - xq as f64) / (xi as f64 - xq as f64);
            }
        }
        sum += known[xi].unwrap_or_default() * l;
    }
    sum
}

/// The quadratic through three (bin, value) points, at bin k.
fn lagrange3(p: [(usize, Complex64); 3], k: usize) -> Complex64 {
    let x = k as f64;
    let [(x0, y0), (x1, y1), (x2, y2)] = p.map(|(k, v)| (k as f64, v));
    y0 * ((x - x1) * (x - x2) / ((x0 - x1) * (x0 - x2)))
        + y1 * ((x - x0) * (x - x2) / ((x1 - x0) * (x1 - x2)))
        + y2 * ((x - x0) * (x - x1) / ((x2 - x0) * (x2 - x1)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two waves beating (a Rayleigh-like and a weaker P-like arrival with
    /// geometric decay): the interpolated grid is within
    /// 10 x tol of the exact function at every bin, with a fraction of the
    /// evaluations.
    #[test]
    fn interpolation_error_is_controlled() {
        let calls = std::sync::atomic::AtomicUsize::new(0);
        let f = |w: f64| {
            calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            let rayleigh = Complex64::from_polar((w + 1.0).sqrt() * (-0.02 * w).exp(), -w * 0.1);
            let p = Complex64::from_polar(0.03 / (1.0 + 0.01 * w), -w * 0.045);
            rayleigh + p
        };
        let (n, dw, tol) = (2001, std::f64::consts::TAU * 0.1, 2e-4);
        let got = sample_smooth(n, dw, tol, f);
        let used = calls.load(std::sync::atomic::Ordering::Relaxed);
        let max = (0..n).map(|k| f(dw * k as f64).norm()).fold(0.0, f64::max);
        for (k, v) in got.iter().enumerate() {
            let want = f(dw * k as f64);
            assert!(
                (v - want).norm() <= 10.0 * tol * want.norm().max(FLOOR * max),
                "bin {k}: {v} vs {want}"
            );
        }
        assert!(used < n / 3, "{used} evaluations for {n} bins");
    }

    /// Three arrivals 0.6, 0.45 and 0.3 s late (a layered field near
    /// 100 m: a slow mode, a faster one and a body wave), beating every
    /// 33-67 bins at 0.1 Hz: the quadratics fail almost everywhere and
    /// compute nearly every bin (2036 evaluations for 2001 bins); the
    /// higher-order interpolation is within tol of the exact function at
    /// every bin (worst seen 1.1e-5) with fewer than two thirds of the
    /// quadratics' evaluations (1295).
    #[test]
    fn high_order_interpolation_is_controlled_with_fewer_evaluations() {
        let f = |w: f64| {
            let a = Complex64::from_polar(1.0 / (1.0 + 0.01 * w), -w * 0.6);
            let b = Complex64::from_polar(0.5 * (-0.002 * w).exp(), -w * 0.45);
            let p = Complex64::from_polar(0.2, -w * 0.3);
            a + b + p
        };
        let (n, dw, tol) = (2001, std::f64::consts::TAU * 0.1, 1e-3);
        let counted = |high: bool| {
            let calls = std::sync::atomic::AtomicUsize::new(0);
            let g = |w: f64| {
                calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                f(w)
            };
            let got = sample(n, dw, tol, FLOOR, high, g);
            (got, calls.load(std::sync::atomic::Ordering::Relaxed))
        };
        let (quadratic, used_quadratic) = counted(false);
        let (high, used_high) = counted(true);
        let max = (0..n).map(|k| f(dw * k as f64).norm()).fold(0.0, f64::max);
        let mut worst: f64 = 0.0;
        for (k, (h, q)) in high.iter().zip(&quadratic).enumerate() {
            let want = f(dw * k as f64);
            let scale = want.norm().max(FLOOR * max);
            worst = worst.max((h - want).norm() / scale);
            assert!((h - want).norm() <= tol * scale, "bin {k}: {h} vs {want}");
            assert!((q - want).norm() <= tol * scale, "bin {k}: {q} vs {want}");
        }
        eprintln!("worst {worst:e}: {used_high} evaluations against {used_quadratic}");
        assert!(used_quadratic > 3 * n / 4, "{used_quadratic}");
        assert!(
            3 * used_high < 2 * used_quadratic,
            "{used_high} vs {used_quadratic}"
        );
    }

    /// A response that cannot be interpolated (random phases) is computed
    /// at every bin, exactly.
    #[test]
    fn rough_response_is_computed_everywhere() {
        let f = |w: f64| Complex64::from_polar(1.0, (w * 1e3).sin() * 1e3);
        for high in [false, true] {
            let got = sample(301, 0.5, 1e-4, FLOOR, high, f);
            for (k, v) in got.iter().enumerate() {
                assert!((v - f(0.5 * k as f64)).norm() < 1e-12, "bin {k}");
            }
        }
        assert!(sample_smooth(0, 0.5, 1e-4, f).is_empty());
        assert_eq!(sample_smooth(1, 0.5, 1e-4, f), vec![f(0.0)]);
    }
}
