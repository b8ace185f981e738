//! Sweeps: the model over a grid of speeds, distances and loss factors,
//! in a fixed case order, computed in parallel and written as they come.
//!
//! Case order is speed-major: for each speed, each range, each loss factor.
//! Case `i` (0-based) belongs to shard `i mod N + 1` of N, so shards
//! interleave and each covers the whole speed range.

use num_complex::Complex64;

use crate::model::pipeline::{FixedStages, Transform};
use crate::model::{Scenario, Spectrum};
use crate::peaks::{largest_and_finite, principal_peaks_given, Explainers, Peak};
use crate::{Error, Result};

mod lanes;
pub use lanes::LANES;

/// Most values one list or range may expand to.
pub const MAX_VALUES: usize = 10_000_000;

/// Parse `START:STOP:STEP` (STOP included when it falls on the grid, to a
/// relative 1e-9 of STEP), a comma list `a,b,c` (taken as given), or one
/// number. `flag` names the option in errors.
pub fn parse_values(flag: &str, text: &str) -> Result<Vec<f64>> {
    let bad = |why: String| Error::Usage(format!("{flag} {text:?}: {why}"));
    let number = |s: &str| -> Result<f64> {
        let s = s.trim();
        let x: f64 = s
            .parse()
            .map_err(|_| bad(format!("{s:?} is not a number")))?;
        if x.is_finite() {
            Ok(x)
        } else {
            Err(bad(format!("{s} is not finite")))
        }
    };
    let text_t = text.trim();
    if text_t.is_empty() {
        return Err(bad(
            "empty: give START:STOP:STEP, a comma list or a number".into()
        ));
    }
    if text_t.contains(':') {
        let parts: Vec<&str> = text_t.split(':').collect();
        let [start, stop, step] = parts.as_slice() else {
            return Err(bad("a range is START:STOP:STEP (three numbers)".into()));
        };
        let (start, stop, step) = (number(start)?, number(stop)?, number(step)?);
        if step <= 0.0 {
            return Err(bad(format!("STEP = {step} must be > 0")));
        }
        if stop < start {
            return Err(bad(format!("STOP = {stop} is below START = {start}")));
        }
        let n = ((stop - start) / step * (1.0 + 1e-12) + 1e-9).floor();
        if n + 1.0 > MAX_VALUES as f64 {
            return Err(bad(format!(
                "{} values, more than the limit of {MAX_VALUES}",
                n + 1.0
            )));
        }
        // start + i·step (not a running sum) so that values are reproducible,
        // rounded to the decimals of START and STEP (3.9, not 3.9000000000000004).
        return Ok((0..=n as usize)
            .map(|i| crate::model::decimal::grid_point(start, i, step))
            .collect());
    }
    let values = text_t
        .split(',')
        .map(|s| {
            if s.trim().is_empty() {
                Err(bad("an empty item in the list".into()))
            } else {
                number(s)
            }
        })
        .collect::<Result<Vec<f64>>>()?;
    Ok(values)
}

/// `--shard K/N`: 1 ≤ K ≤ N.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Shard {
    /// This shard, 1-based.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl Shard {
    /// The whole sweep.
    pub const ALL: Shard = Shard { index: 1, count: 1 };

    /// Parse `K/N`.
    pub fn parse(text: &str) -> Result<Self> {
        let bad = || {
            Error::Usage(format!(
                "--shard {text:?}: give K/N with 1 <= K <= N, e.g. 2/8"
            ))
        };
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let (index, count): (usize, usize) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if index == 0 || count == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// Does case `i` (0-based, in full-sweep order) belong to this shard?
    pub fn contains(&self, i: usize) -> bool {
        i % self.count == self.index - 1
    }
}

/// One case of a sweep.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Case {
    /// Position in the full (unsharded) sweep, 0-based.
    pub index: usize,
    /// V, m/s.
    pub speed_m_s: f64,
    /// ρ, m.
    pub range_m: f64,
    /// γ.
    pub loss_factor: f64,
    /// Whether γ replaces the loss factor of every layer of a layered
    /// ground too (a swept `--loss-factor`), not only the half space's.
    #[serde(skip)]
    pub every_layer: bool,
}

/// The cases of a sweep (speed-major), restricted to one shard, as a list
/// (small sweeps and tests; a sweep computes them from their index,
/// [`CaseGrid`]).
pub fn cases(speeds: &[f64], ranges: &[f64], losses: &[f64], shard: Shard) -> Vec<Case> {
    let grid = CaseGrid {
        speeds,
        ranges,
        loss_factors: losses,
        every_layer: false,
    };
    grid.indices(shard).map(|i| grid.case(i)).collect()
}

/// The cases of a sweep as a function of their index, so that none need be
/// stored: case i (speed-major) has speed i / (R L), range (i / L) mod R,
/// loss factor i mod L, for R ranges and L loss factors.
#[derive(Debug, Clone, Copy)]
pub struct CaseGrid<'a> {
    /// V, m/s.
    pub speeds: &'a [f64],
    /// ρ, m (with a geometry: the first axle's positions).
    pub ranges: &'a [f64],
    /// γ.
    pub loss_factors: &'a [f64],
    /// [`Case::every_layer`] of every case.
    pub every_layer: bool,
}

impl CaseGrid<'_> {
    /// Cases of the whole sweep.
    pub fn len(&self) -> usize {
        self.speeds.len() * self.combinations()
    }

    /// No case at all.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// (range, loss factor) combinations: cases per speed.
    pub fn combinations(&self) -> usize {
        self.ranges.len() * self.loss_factors.len()
    }

    /// Case `index` of the whole sweep (below [`Self::len`]).
    pub fn case(&self, index: usize) -> Case {
        let l = self.loss_factors.len();
        Case {
            index,
            speed_m_s: self.speeds[index / self.combinations()],
            range_m: self.ranges[(index / l) % self.ranges.len()],
            loss_factor: self.loss_factors[index % l],
            every_layer: self.every_layer,
        }
    }

    /// The indices of one shard's cases, in order.
    pub fn indices(&self, shard: Shard) -> std::iter::StepBy<std::ops::Range<usize>> {
        (shard.index - 1..self.len().max(shard.index - 1)).step_by(shard.count)
    }

    /// How many cases one shard holds.
    pub fn count_in(&self, shard: Shard) -> usize {
        self.len()
            .saturating_sub(shard.index - 1)
            .div_ceil(shard.count)
    }

    /// The speed rows of combination `combo` (0-based, in case order) that
    /// fall into `shard`: the speed indices s with s·C + combo ≡ K − 1
    /// (mod N), an arithmetic progression `(first, stride, count)`, C the
    /// combinations, K/N the shard; None when the shard holds none.
    pub fn rows_in(&self, shard: Shard, combo: usize) -> Option<(usize, usize, usize)> {
        let (c, n) = (self.combinations(), shard.count);
        let stride = n / gcd(c % n, n);
        // The first solution lies below the stride, if there is one.
        let first =
            (0..stride.min(self.speeds.len())).find(|&s| (s * c + combo) % n == shard.index - 1)?;
        Some((first, stride, (self.speeds.len() - 1 - first) / stride + 1))
    }
}

/// Greatest common divisor (gcd(0, n) = n).
fn gcd(mut a: usize, mut b: usize) -> usize {
    while a != 0 {
        (a, b) = (b % a, a);
    }
    b
}

/// The scenario of one case (the base with its speed, range, loss factor).
pub fn scenario_for(base: &Scenario, case: &Case) -> Result<Scenario> {
    let mut sc = base.clone();
    let flag = |e: Error, name: &str| e.with_origin("command line").renamed(name);
    sc.vehicle = sc
        .vehicle
        .with_speed(case.speed_m_s)
        .map_err(|e| flag(e, "--speed"))?;
    sc.site = if case.every_layer {
        sc.site.with_loss_factor(case.loss_factor)
    } else {
        sc.site.with_half_space_loss_factor(case.loss_factor)
    }
    .map_err(|e| flag(e, "--loss-factor"))?;
    match &mut sc.geometry {
        // A placed vehicle: the case's second value is the first axle's
        // position along the path; `range_m` its distance, for summaries.
        Some(g) => {
            g.position_m = case.range_m;
            sc.range_m = g.position_m.hypot(g.offset_m);
        }
        None => sc.range_m = case.range_m,
    }
    Ok(sc)
}

/// What one case yields.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The case.
    pub case: Case,
    /// Its spectra (None when spectra are not kept).
    pub spectrum: Option<Spectrum>,
    /// |v_z| on the grid (kept for heat maps).
    pub velocity: Vec<f64>,
    /// The largest finite |v_z|, None where it is below
    /// [`crate::model::check::UNDERFLOW`] (an underflowed field):
    /// [`crate::peaks::significant_max_of`] of `velocity`.
    pub significant_max: Option<f64>,
    /// Its strongest explained peaks.
    pub peaks: Vec<Peak>,
}

/// Compute one case. `fixed` are the speed-independent stages of its range
/// and loss factor ([`Scenario::fixed_stages`]), if the caller has them.
pub fn run_case(
    base: &Scenario,
    case: &Case,
    fixed: Option<&FixedStages>,
    n_peaks: usize,
    keep_spectrum: bool,
) -> Result<Outcome> {
    run_case_with(
        base,
        case,
        fixed,
        n_peaks,
        keep_spectrum,
        &mut Scratch::default(),
    )
}

/// Buffers one thread reuses from case to case ([`run_case_with`]).
#[derive(Debug, Default)]
pub struct Scratch {
    /// The bin frequencies of the last grid (df, bins) seen.
    frequency_hz: Vec<f64>,
    grid: Option<(u64, usize)>,
    /// z_r, then the axle sum, per bin.
    track_input: Vec<Complex64>,
    axle_sum: Vec<Complex64>,
    /// −E_1n/V per axle.
    delays: Vec<f64>,
    /// |v_z| buffers handed back ([`Scratch::recycle`]), reused by the next
    /// cases instead of new zeroed allocations.
    spare: Vec<Vec<f64>>,
}

impl Scratch {
    /// Keep `buffer` (an outcome's |v_z| that is no longer needed) for a
    /// later case of this thread.
    pub fn recycle(&mut self, buffer: Vec<f64>) {
        if self.spare.len() < 2 * LANES {
            self.spare.push(buffer);
        }
    }

    /// A buffer of `n` numbers, each to be overwritten: a recycled one, or
    /// new.
    fn buffer(&mut self, n: usize) -> Vec<f64> {
        let mut b = self.spare.pop().unwrap_or_default();
        b.resize(n, 0.0);
        b
    }

    /// The bins 0, Δf, …, as [`Scenario::compute_with`] lists them.
    fn frequencies(&mut self, df_hz: f64, n: usize) -> &[f64] {
        if self.grid != Some((df_hz.to_bits(), n)) {
            let bins = crate::model::decimal::Grid::new(0.0, df_hz);
            self.frequency_hz.clear();
            self.frequency_hz.extend((0..n).map(|k| bins.point(k)));
            self.grid = Some((df_hz.to_bits(), n));
        }
        &self.frequency_hz
    }
}

/// [`run_case`] with this thread's buffers. When only |v_z| is wanted (no
/// spectra kept) from given stages, by the closed form of Eq 2, and every
/// axle at one distance (the common sweep), the velocity is computed by
/// [`velocity_magnitudes`]: the same operations in the same order as
/// [`Scenario::compute_with`], so the same numbers bit for bit, without the
/// spectrum's columns (tested against it).
pub fn run_case_with(
    base: &Scenario,
    case: &Case,
    fixed: Option<&FixedStages>,
    n_peaks: usize,
    keep_spectrum: bool,
    scratch: &mut Scratch,
) -> Result<Outcome> {
    let sc = scenario_for(base, case)?;
    let fast = fixed.filter(|f| {
        !keep_spectrum
            && sc.transform == Transform::Exact
            && sc.geometry.is_none()
            && f.green_per_axle.is_empty()
    });
    let mut velocity = Vec::new();
    let spectrum = match (fast, fixed) {
        (Some(f), _) => {
            sc.validate()?;
            velocity_magnitudes(&sc, f, scratch, &mut velocity)?;
            None
        }
        (None, Some(f)) => Some(sc.compute_with(f)?),
        (None, None) => Some(sc.compute()?),
    };
    if let Some(s) = &spectrum {
        velocity = Spectrum::magnitudes(&s.velocity);
    }
    Ok(finish(
        &sc,
        case,
        spectrum.filter(|_| keep_spectrum),
        velocity,
        None,
        n_peaks,
        scratch,
    ))
}

/// A case's outcome from its |v_z|: the peaks.
fn finish(
    sc: &Scenario,
    case: &Case,
    spectrum: Option<Spectrum>,
    velocity: Vec<f64>,
    largest: Option<f64>,
    n_peaks: usize,
    scratch: &mut Scratch,
) -> Outcome {
    let ex = Explainers::for_vehicle(
        &sc.vehicle,
        sc.grid.window_s,
        sc.grid.df_hz,
        sc.grid.fmax_hz,
    );
    // The kernel's maximum, where it has one, is that of finite numbers.
    let maxima = largest.map_or_else(|| largest_and_finite(&velocity), |m| (m, m));
    let frequency_hz = scratch.frequencies(sc.grid.df_hz, sc.grid.n_bins());
    let peaks = principal_peaks_given(frequency_hz, &velocity, maxima, &ex, n_peaks);
    Outcome {
        case: *case,
        spectrum,
        significant_max: (maxima.1 >= crate::model::check::UNDERFLOW).then_some(maxima.1),
        velocity,
        peaks,
    }
}

/// [`run_case_with`] for each of `cases`, in order, the same outcomes: when
/// they are [`LANES`] peaks-only cases of one range and loss factor on its
/// `fixed` stages and the processor has AVX2, computed together, one case
/// per lane of a vector (the same numbers bit for bit: `lanes`); otherwise
/// one after another.
pub fn run_cases_with(
    base: &Scenario,
    cases: &[Case],
    fixed: Option<&FixedStages>,
    n_peaks: usize,
    keep_spectrum: bool,
    scratch: &mut Scratch,
) -> Vec<Result<Outcome>> {
    let together = lanes::available() && !keep_spectrum;
    together
        .then(|| four_at_once(base, cases, fixed?, n_peaks, scratch))
        .flatten()
        .unwrap_or_else(|| {
            cases
                .iter()
                .map(|c| run_case_with(base, c, fixed, n_peaks, keep_spectrum, scratch))
                .collect()
        })
}

/// [`LANES`] peaks-only cases by the vector kernel, or None where one of
/// them would not take the scalar fast path of [`run_case_with`] (or fails):
/// another range or loss factor than the first, a placed vehicle, the FFT,
/// less than one whole pulse in the window, a tabulated profile, many axles.
fn four_at_once(
    base: &Scenario,
    cases: &[Case],
    fixed: &FixedStages,
    n_peaks: usize,
    scratch: &mut Scratch,
) -> Option<Vec<Result<Outcome>>> {
    let cases: &[Case; LANES] = cases.try_into().ok()?;
    let first = cases[0];
    let same = |c: &Case| {
        c.range_m.to_bits() == first.range_m.to_bits()
            && c.loss_factor.to_bits() == first.loss_factor.to_bits()
            && c.every_layer == first.every_layer
    };
    if !cases.iter().all(same) || !fixed.green_per_axle.is_empty() {
        return None;
    }
    let scenarios: Vec<Scenario> = cases
        .iter()
        .map(|c| scenario_for(base, c).ok())
        .collect::<Option<_>>()?;
    let sc0 = &scenarios[0];
    let n = sc0.grid.n_bins();
    let fits = |sc: &Scenario| {
        sc.transform == Transform::Exact
            && sc.geometry.is_none()
            && sc.grid == sc0.grid
            && sc.validate().is_ok()
    };
    if fixed.green.len() != n
        || !scenarios.iter().all(fits)
        || sc0.vehicle.axles().positions_m().len() > lanes::MAX_AXLES
    {
        return None;
    }
    let plans: Vec<_> = scenarios
        .iter()
        .map(|sc| {
            crate::model::TrackInput::new(
                sc.vehicle.profile(),
                sc.vehicle.speed_m_s(),
                sc.grid.window_s,
            )
            .ok()?
            .whole_pulses()
        })
        .collect::<Option<_>>()?;
    let plans: [_; LANES] = plans.try_into().ok()?;
    // −E_1n/V, as `Axles::phase_sums_into` has them.
    let delays: Vec<[f64; LANES]> = sc0
        .vehicle
        .axles()
        .positions_m()
        .iter()
        .map(|&e| std::array::from_fn(|l| -e / scenarios[l].vehicle.speed_m_s()))
        .collect();
    let mut velocity: [Vec<f64>; LANES] = std::array::from_fn(|_| scratch.buffer(n));
    let (finite, largest) = lanes::velocity_magnitudes(
        &lanes::Inputs {
            plans: &plans,
            delays: &delays,
            df_hz: sc0.grid.df_hz,
            fixed,
        },
        &mut velocity,
    );
    let mut outcomes = Vec::with_capacity(LANES);
    for (l, v) in velocity.into_iter().enumerate() {
        let mut v = v;
        let sc = &scenarios[l];
        if !finite[l] {
            // The scalar path, which leaves a non-finite number to compute_with.
            if let Err(e) = velocity_magnitudes(sc, fixed, scratch, &mut v) {
                outcomes.push(Err(e));
                continue;
            }
        }
        let largest = finite[l].then_some(largest[l]);
        outcomes.push(Ok(finish(
            sc, &cases[l], None, v, largest, n_peaks, scratch,
        )));
    }
    Some(outcomes)
}

/// The positions of `indices` (case indices of a sweep with `combinations`
/// (range, loss factor) combinations) grouped for [`run_cases_with`]: the
/// cases of one combination, in order, [`LANES`] to a group (the last of
/// each combination may hold fewer).
pub fn lane_groups(indices: &[usize], combinations: usize) -> Vec<Vec<usize>> {
    let mut open: std::collections::HashMap<usize, Vec<usize>> = Default::default();
    let mut groups = Vec::with_capacity(indices.len().div_ceil(LANES) + combinations.min(64));
    for (pos, &i) in indices.iter().enumerate() {
        let g = open.entry(i % combinations.max(1)).or_default();
        g.push(pos);
        if g.len() == LANES {
            groups.push(std::mem::take(g));
        }
    }
    let mut rest: Vec<Vec<usize>> = open.into_values().filter(|g| !g.is_empty()).collect();
    rest.sort();
    groups.extend(rest);
    groups
}

/// |v_z| of a validated scenario on its speed-independent stages, into
/// `out`: z_r by the closed form of Eq 2 ([`crate::model::TrackInput::transform_grid_into`]),
/// the axle sum of Eq 10 by phasors, then per bin
///
/// ```text
/// |v_z| = |((2K_t(Z − 1) · z_r) · Σ_n e^{−iωE_1n/V}) · G|       (Eqs 7, 10, 11)
/// ```
///
/// in [`Scenario::compute_with`]'s order of products, so that every number
/// is the same as there, bit for bit. A non-finite number anywhere is left
/// to `compute_with`, which names the column.
pub fn velocity_magnitudes(
    sc: &Scenario,
    fixed: &FixedStages,
    scratch: &mut Scratch,
    out: &mut Vec<f64>,
) -> Result<()> {
    let n = sc.grid.n_bins();
    assert_eq!(fixed.green.len(), n, "fixed stages of another grid");
    let track = crate::model::TrackInput::new(
        sc.vehicle.profile(),
        sc.vehicle.speed_m_s(),
        sc.grid.window_s,
    )?;
    let d_omega = std::f64::consts::TAU * sc.grid.df_hz;
    let zero = Complex64::new(0.0, 0.0);
    scratch.track_input.resize(n, zero);
    scratch.axle_sum.resize(n, zero);
    track.transform_grid_into(sc.grid.df_hz, &mut scratch.track_input);
    sc.vehicle.axles().phase_sums_into(
        d_omega,
        sc.vehicle.speed_m_s(),
        &mut scratch.axle_sum,
        &mut scratch.delays,
    );
    out.clear();
    out.resize(n, 0.0);
    // 0 while every number is finite (x · 0 is NaN for x infinite or NaN).
    let mut not_finite = 0.0;
    let columns = scratch
        .track_input
        .iter()
        .zip(&scratch.axle_sum)
        .zip(fixed.axle_force_per_input.iter().zip(&fixed.green));
    for (o, ((&z, &axles), (&h, &g))) in out.iter_mut().zip(columns) {
        let force_axle = h * z;
        let force_vehicle = force_axle * axles;
        let v = force_vehicle * g;
        not_finite += (z.re + z.im + force_axle.re + force_axle.im) * 0.0
            + (force_vehicle.re + force_vehicle.im + v.re + v.im) * 0.0;
        *o = crate::model::pipeline::magnitude(v);
    }
    if not_finite != 0.0 {
        // A sum of finite numbers can overflow too: let the full path decide.
        let s = sc.compute_with(fixed)?;
        out.clear();
        out.extend(
            s.velocity
                .iter()
                .map(|&v| crate::model::pipeline::magnitude(v)),
        );
    }
    Ok(())
}

/// The headers with `position_m` in place of `range_m`, for a sweep with
/// `--offset` (the second axis is then the position along the path).
pub fn header_for(header: &str, placed: bool) -> String {
    if placed {
        header.replacen("range_m", "position_m", 1)
    } else {
        header.to_string()
    }
}

#[cfg(feature = "io")]
pub use crate::output::csv::{peak_rows, spectra_rows, PEAKS_HEADER, SPECTRA_HEADER};

/// Bytes of `spectra.csv` per case, for the size check (a row is about
/// 8 numbers of up to 22 characters).
pub fn estimated_bytes_per_case(bins: usize) -> u64 {
    bins as u64 * 150
}

/// The transform a sweep uses by default: the closed form, which is exact
/// and (at 2001 bins) faster than the FFT.
pub const DEFAULT_TRANSFORM: Transform = Transform::Exact;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_include_stop_on_the_grid() {
        let v = parse_values("--speed", "1:15:0.1").unwrap();
        assert_eq!(v.len(), 141);
        assert_eq!(v[0], 1.0);
        assert!((v[140] - 15.0).abs() < 1e-12);
        assert_eq!(parse_values("--speed", "1:2:0.3").unwrap().len(), 4); // 1, 1.3, 1.6, 1.9
        assert_eq!(
            parse_values("--range", "11.8,30,100").unwrap(),
            vec![11.8, 30.0, 100.0]
        );
        assert_eq!(parse_values("--range", "5").unwrap(), vec![5.0]);
        assert_eq!(parse_values("--range", "3:3:1").unwrap(), vec![3.0]);
    }

    #[test]
    fn bad_ranges_are_refused_clearly() {
        for (text, fragment) in [
            ("1:15:0", "STEP = 0 must be > 0"),
            ("1:15:-1", "STEP = -1 must be > 0"),
            ("15:1:0.1", "STOP = 1 is below START = 15"),
            ("", "empty"),
            ("1,,2", "an empty item"),
            ("1:2", "three numbers"),
            ("a,b", "\"a\" is not a number"),
            ("1:nan:1", "not finite"),
            ("0:1e9:1e-3", "more than the limit"),
        ] {
            let e = parse_values("--speed", text).unwrap_err().to_string();
            assert!(
                e.starts_with("--speed") && e.contains(fragment),
                "{text:?}: {e}"
            );
        }
    }

    #[test]
    fn shards_partition_the_cases() {
        let speeds = parse_values("--speed", "1:10:1").unwrap();
        let all = cases(&speeds, &[10.0, 20.0], &[0.05], Shard::ALL);
        assert_eq!(all.len(), 20);
        let mut joined: Vec<usize> = (1..=3)
            .flat_map(|k| {
                cases(
                    &speeds,
                    &[10.0, 20.0],
                    &[0.05],
                    Shard { index: k, count: 3 },
                )
            })
            .map(|c| c.index)
            .collect();
        joined.sort();
        assert_eq!(joined, (0..20).collect::<Vec<_>>());
        assert!(
            Shard::parse("0/3").is_err()
                && Shard::parse("4/3").is_err()
                && Shard::parse("x").is_err()
        );
        assert_eq!(Shard::parse("2/3").unwrap(), Shard { index: 2, count: 3 });
    }

    /// The fast |v_z| is the pipeline's bit for bit for a tabulated link
    /// profile under a 2-DOF body too (examples/leopard1_links.toml), from
    /// below one link in the window to 15 m/s.
    #[test]
    fn fast_velocity_with_table_and_two_dof_body() {
        let v = crate::config::vehicle_from_str(
            "examples/leopard1_links.toml",
            include_str!("../examples/leopard1_links.toml"),
        )
        .unwrap();
        let (g, _) = crate::config::load_ground("sand").unwrap();
        let mut scratch = Scratch::default();
        for speed in [0.4, 1.0, 3.9, 15.0] {
            let sc = crate::model::Scenario::new(
                v.clone().with_speed(speed).unwrap(),
                g.site.clone(),
                11.8,
            )
            .unwrap();
            let fixed = sc.fixed_stages();
            let mut fast = Vec::new();
            velocity_magnitudes(&sc, &fixed, &mut scratch, &mut fast).unwrap();
            let slow = Spectrum::magnitudes(&sc.compute_with(&fixed).unwrap().velocity);
            assert!(
                fast.iter()
                    .zip(&slow)
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "{speed}"
            );
        }
    }

    /// The fast |v_z| of a peaks-only case is the full pipeline's, bit for
    /// bit, and so are its peaks: both vehicles, speeds from below one pulse
    /// in the window (the pulse-by-pulse fallback of Eq 2) to 15 m/s, near
    /// and far, lossy and nearly elastic, the paper's grid and another.
    #[test]
    fn fast_velocity_is_the_pipeline_s_bit_for_bit() {
        let mut scratch = Scratch::default();
        for name in ["leopard1", "fuchs"] {
            let (mut base, _) = crate::figures::paper_scenario(name).unwrap();
            base.transform = Transform::Exact; // the fast path's (already the default)
            for grid in [
                base.grid,
                crate::model::Grid::new(1.3, 0.05, 120.0).unwrap(),
                crate::model::Grid::new(0.05, 0.5, 200.0).unwrap(),
            ] {
                let base = base.clone().with_grid(grid);
                let speeds = [1.0, 2.2, 3.9, 7.3, 11.13, 15.0];
                let grid_of_cases = CaseGrid {
                    speeds: &speeds,
                    ranges: &[3.0, 11.8, 250.0],
                    loss_factors: &[0.001, 0.05, 0.3],
                    every_layer: false,
                };
                for i in 0..grid_of_cases.len() {
                    let case = grid_of_cases.case(i);
                    let sc = scenario_for(&base, &case).unwrap();
                    if sc.validate().is_err() {
                        continue; // a window shorter than a pulse
                    }
                    let fixed = sc.fixed_stages();
                    // The fast path itself, and through run_case_with.
                    let mut v = Vec::new();
                    velocity_magnitudes(&sc, &fixed, &mut scratch, &mut v).unwrap();
                    let fast =
                        run_case_with(&base, &case, Some(&fixed), 5, false, &mut scratch).unwrap();
                    let full = sc.compute_with(&fixed).unwrap();
                    let slow = Spectrum::magnitudes(&full.velocity);
                    assert_eq!(v, fast.velocity);
                    assert!(
                        fast.velocity.len() == slow.len()
                            && fast
                                .velocity
                                .iter()
                                .zip(&slow)
                                .all(|(a, b)| a.to_bits() == b.to_bits()),
                        "{name} {case:?} {grid:?}"
                    );
                    let ex = Explainers::for_vehicle(
                        &sc.vehicle,
                        grid.window_s,
                        grid.df_hz,
                        grid.fmax_hz,
                    );
                    assert_eq!(
                        fast.peaks,
                        crate::peaks::principal_peaks(&full.frequency_hz, &slow, &ex, 5),
                        "{name} {case:?}"
                    );
                }
            }
        }
    }

    /// Four cases at once are the scalar path's, bit for bit, |v_z| and
    /// peaks: both vehicles, three grids, speeds in groups of four that
    /// straddle a change in the number of whole pulses in the window, that
    /// put the pulse rate on a bin (the whole pulse's resonance branch) and
    /// its harmonics on bins (the Dirichlet kernel's), lanes with and without
    /// edge pulses, near and far, lossy and nearly elastic. Through
    /// `four_at_once` (AVX2 here when the processor has it) and the kernel
    /// without AVX2.
    #[test]
    fn four_lanes_are_the_scalar_path_bit_for_bit() {
        let mut scratch = Scratch::default();
        let (mut resonant, mut taken) = (0, 0);
        for name in ["leopard1", "fuchs"] {
            let (mut base, _) = crate::figures::paper_scenario(name).unwrap();
            base.transform = Transform::Exact;
            let pitch = base.vehicle.profile().pitch_m();
            for grid in [
                base.grid,
                crate::model::Grid::new(1.3, 0.05, 120.0).unwrap(),
                crate::model::Grid::new(0.05, 0.5, 200.0).unwrap(),
            ] {
                let base = base.clone().with_grid(grid);
                // f_tr = 23 Hz and 4 Hz on the bins; 0.5 s windows of 5 and
                // 6 whole pulses, etc.
                let on_bin = [23.0 * pitch, 4.0 * pitch];
                let speeds = [
                    1.0, 1.013, 1.5, 2.2, //
                    on_bin[0], 3.9, on_bin[1], 7.3, //
                    11.13, 11.2, 14.9, 15.0,
                ];
                let grid_of_cases = CaseGrid {
                    speeds: &speeds,
                    ranges: &[3.0, 11.8, 250.0],
                    loss_factors: &[0.001, 0.3],
                    every_layer: false,
                };
                let combos = grid_of_cases.combinations();
                for combo in 0..combos {
                    let c0 = grid_of_cases.case(combo);
                    let fixed = scenario_for(&base, &c0).unwrap().fixed_stages();
                    for four in speeds.chunks(LANES) {
                        let cases: Vec<Case> =
                            four.iter().map(|&v| Case { speed_m_s: v, ..c0 }).collect();
                        let scs: Vec<Scenario> = cases
                            .iter()
                            .map(|c| scenario_for(&base, c).unwrap())
                            .collect();
                        let plans: Vec<_> = scs
                            .iter()
                            .filter(|sc| sc.validate().is_ok())
                            .filter_map(|sc| {
                                crate::model::TrackInput::new(
                                    sc.vehicle.profile(),
                                    sc.vehicle.speed_m_s(),
                                    grid.window_s,
                                )
                                .unwrap()
                                .whole_pulses()
                            })
                            .collect();
                        let together = four_at_once(&base, &cases, &fixed, 5, &mut scratch);
                        // Taken exactly when every lane has a whole pulse in
                        // a valid window (a window shorter than a pulse is
                        // refused, less than one whole pulse is the scalar
                        // pulse-by-pulse sum).
                        assert_eq!(together.is_some(), plans.len() == LANES, "{name} {cases:?}");
                        let (Some(together), Ok(plans)) = (together, <[_; LANES]>::try_from(plans))
                        else {
                            continue;
                        };
                        taken += 1;
                        // The kernel compiled without AVX2, on the same plans.
                        let delays: Vec<[f64; LANES]> = scs[0]
                            .vehicle
                            .axles()
                            .positions_m()
                            .iter()
                            .map(|&e| std::array::from_fn(|l| -e / four[l]))
                            .collect();
                        let mut plain: [Vec<f64>; LANES] =
                            std::array::from_fn(|_| vec![0.0; grid.n_bins()]);
                        let (finite, largest) = lanes::kernel_without_avx2(
                            &lanes::Inputs {
                                plans: &plans,
                                delays: &delays,
                                df_hz: grid.df_hz,
                                fixed: &fixed,
                            },
                            &mut plain,
                        );
                        assert_eq!(finite, [true; LANES]);
                        for (l, (case, got)) in cases.iter().zip(together).enumerate() {
                            let got = got.unwrap();
                            let one =
                                run_case_with(&base, case, Some(&fixed), 5, false, &mut scratch)
                                    .unwrap();
                            let bits =
                                |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                            assert_eq!(bits(&got.velocity), bits(&one.velocity), "{name} {case:?}");
                            assert_eq!(bits(&plain[l]), bits(&one.velocity), "{name} {case:?}");
                            assert_eq!(got.peaks, one.peaks, "{name} {case:?}");
                            assert_eq!(got.case, *case);
                            // The kernel's maximum is the pass over |v_z|'s.
                            let (max, finite_max) = largest_and_finite(&one.velocity);
                            assert_eq!(largest[l].to_bits(), max.to_bits());
                            assert_eq!(max.to_bits(), finite_max.to_bits());
                            assert_eq!(got.significant_max, one.significant_max);
                            assert_eq!(
                                one.significant_max,
                                crate::peaks::significant_max_of(&one.velocity)
                            );
                            let big_omega = std::f64::consts::TAU * case.speed_m_s / pitch;
                            resonant += (0..grid.n_bins())
                                .filter(|&k| {
                                    let omega = std::f64::consts::TAU * grid.df_hz * k as f64;
                                    (omega - big_omega).abs()
                                        <= crate::model::track_input::RESONANCE_BAND * big_omega
                                })
                                .count();
                        }
                    }
                }
            }
        }
        // The resonance branch was taken (f_tr on a bin), and most groups
        // (2 vehicles, 3 grids, 6 combinations, 3 groups: 108).
        assert!(resonant > 0);
        assert!(taken >= 80, "{taken} groups taken");
    }

    /// Groups the kernel cannot take (mixed ranges, a case whose window is
    /// shorter than a pulse, a tabulated link profile, spectra kept, fewer
    /// than LANES cases) give the scalar path's outcomes one by one, errors
    /// included.
    #[test]
    fn groups_outside_the_kernel_fall_back() {
        let mut scratch = Scratch::default();
        let (base, _) = crate::figures::paper_scenario("leopard1").unwrap();
        let mut table = base.clone();
        table.vehicle = crate::config::vehicle_from_str(
            "examples/leopard1_links.toml",
            include_str!("../examples/leopard1_links.toml"),
        )
        .unwrap();
        let case = |v: f64, r: f64| Case {
            index: 0,
            speed_m_s: v,
            range_m: r,
            loss_factor: 0.05,
            every_layer: false,
        };
        let fixed = scenario_for(&base, &case(1.0, 11.8))
            .unwrap()
            .fixed_stages();
        let mixed = [
            case(1.0, 11.8),
            case(2.0, 30.0),
            case(3.0, 11.8),
            case(4.0, 11.8),
        ];
        // 0.2 m/s: a pulse of 0.169 m lasts 0.85 s, longer than the window.
        let slow = [
            case(0.2, 11.8),
            case(2.0, 11.8),
            case(3.0, 11.8),
            case(4.0, 11.8),
        ];
        let usual = [
            case(1.0, 11.8),
            case(2.0, 11.8),
            case(3.0, 11.8),
            case(4.0, 11.8),
        ];
        assert!(four_at_once(&base, &mixed, &fixed, 5, &mut scratch).is_none());
        assert!(four_at_once(&base, &slow, &fixed, 5, &mut scratch).is_none());
        assert!(four_at_once(&table, &usual, &fixed, 5, &mut scratch).is_none());
        assert!(four_at_once(&base, &usual[..3], &fixed, 5, &mut scratch).is_none());
        assert!(four_at_once(&base, &usual, &fixed, 5, &mut scratch).is_some());
        for (sc, cases, keep) in [
            (&base, &mixed[..], false),
            (&base, &slow[..], false),
            (&table, &usual[..], false),
            (&base, &usual[..3], false),
            (&base, &usual[..], true),
        ] {
            let got = run_cases_with(sc, cases, Some(&fixed), 5, keep, &mut scratch);
            assert_eq!(got.len(), cases.len());
            for (c, o) in cases.iter().zip(got) {
                match (o, run_case_with(sc, c, Some(&fixed), 5, keep, &mut scratch)) {
                    (Ok(o), Ok(one)) => {
                        assert_eq!(o.velocity, one.velocity);
                        assert_eq!(o.peaks, one.peaks);
                        assert_eq!(o.spectrum.is_some(), keep);
                    }
                    (Err(e), Err(one)) => assert_eq!(e.to_string(), one.to_string()),
                    (o, one) => panic!("{c:?}: {:?} against {:?}", o.is_ok(), one.is_ok()),
                }
            }
        }
    }

    /// Groups hold the positions of one combination's cases, in order, at
    /// most LANES each, and every position once.
    #[test]
    fn lane_groups_partition_by_combination() {
        let indices: Vec<usize> = (5..40).step_by(3).collect(); // a shard's cases
        let groups = lane_groups(&indices, 4);
        let mut seen: Vec<usize> = groups.iter().flatten().copied().collect();
        seen.sort();
        assert_eq!(seen, (0..indices.len()).collect::<Vec<_>>());
        for g in &groups {
            assert!(!g.is_empty() && g.len() <= LANES);
            assert!(g.windows(2).all(|w| w[0] < w[1]));
            assert!(g.iter().all(|&p| indices[p] % 4 == indices[g[0]] % 4));
        }
        // 12 positions, combinations 5, 9, ... 37 mod 4 = 1, 0, 3, 2, 1, ...:
        // three of each, one group each.
        assert_eq!(groups.len(), 4);
        assert_eq!(
            lane_groups(&[0, 1, 2, 3, 4], 1),
            vec![vec![0, 1, 2, 3], vec![4]]
        );
    }

    /// A case from its index is the case the nested loops list, and a
    /// shard's heat-map rows of each combination are the speeds its cases
    /// hold, whatever the shard count shares with the combinations.
    #[test]
    fn cases_from_their_index() {
        let speeds: Vec<f64> = (0..23).map(|i| 1.0 + i as f64).collect();
        let (ranges, losses) = ([10.0, 20.0, 30.0], [0.05, 0.1]);
        let mut nested = Vec::new();
        for &v in &speeds {
            for &r in &ranges {
                for &g in &losses {
                    nested.push((v, r, g));
                }
            }
        }
        let grid = CaseGrid {
            speeds: &speeds,
            ranges: &ranges,
            loss_factors: &losses,
            every_layer: true,
        };
        assert_eq!(grid.len(), nested.len());
        for (i, &(v, r, g)) in nested.iter().enumerate() {
            let c = grid.case(i);
            assert_eq!(
                (c.index, c.speed_m_s, c.range_m, c.loss_factor),
                (i, v, r, g)
            );
            assert!(c.every_layer);
        }
        for count in 1..=14 {
            for index in 1..=count {
                let shard = Shard { index, count };
                let mine: Vec<usize> = grid.indices(shard).collect();
                let expected: Vec<usize> = (0..grid.len()).filter(|&i| shard.contains(i)).collect();
                assert_eq!(mine, expected, "{index}/{count}");
                assert_eq!(grid.count_in(shard), expected.len());
                for combo in 0..grid.combinations() {
                    let rows: Vec<usize> = expected
                        .iter()
                        .filter(|&&i| i % grid.combinations() == combo)
                        .map(|&i| i / grid.combinations())
                        .collect();
                    let progression = grid
                        .rows_in(shard, combo)
                        .map_or(Vec::new(), |(a, d, m)| (0..m).map(|j| a + j * d).collect());
                    assert_eq!(progression, rows, "{index}/{count}, combination {combo}");
                }
            }
        }
    }
}
