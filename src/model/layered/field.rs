//! The wave field of a layered ground: vertical surface velocity per unit
//! vertical point force, the Hankel transform of the layer system's kernel.
//!
//! **The wave field** ([`LayeredGround::displacement_per_force`]): the same
//! layer system in complex arithmetic, with complex speeds c(1 + iγ) per
//! layer, the free surface loaded by a unit point force (a global-matrix
//! formulation, after Knopoff 1964, solved by Gaussian elimination with
//! partial pivoting, block by block from the half space up; each layer on
//! cosh/sinh or, where it is thick against its decay length, on two
//! one-sided exponentials, so that no entry grows), gives the kernel K(k) of u_z = ∫ K J_0(kr) k dk. The half
//! space of the top material comes from Lamb's contour solution
//! ([`crate::model::lamb`]); only K − K_top is integrated, along a path lifted
//! above the real axis (all poles and branch points lie below it), which
//! keeps the integrand smooth whatever γ. Accuracy controls: path height
//! 1.5/r and Gauss-Legendre nodes 0.8/r apart (finer near the origin; the
//! regular panels aligned from the origin, so that a frequency grid shares
//! their J_0), integration limit
//! max(2ω/c_min, 10/h_1) (to the next whole panel), the kernel's
//! interpolant on the pieces where it saves evaluations, and the
//! frequency-sampling tolerance of [`GRID_TOLERANCE`]. Checked against the direct real-axis integral
//! ([`LayeredGround::displacement_direct`]) from 0.1 to 500 Hz and 1 to
//! 500 m, and against pygrt-kit 0.18.0 (generalised reflection-transmission
//! coefficients, Bouchon's discrete wavenumber method) within 2%
//! (tests/integration/full_wave.rs; worst seen 4.2e-3).

use num_complex::Complex64;

use super::interpolant::Interpolant;
use super::system::{LossyMedium, SurfaceSystem};
use super::{kernel_seconds, LayeredGround};
use crate::model::ground::Ground;
use crate::model::principal_sqrt;
use crate::model::quadrature::{gauss_legendre, gauss_legendre_nodes, gauss_legendre_panels};
use crate::model::rayleigh_function::lamb_integrand;

/// Spacing of the lifted path's quadrature nodes, in units of 1/ρ
/// (16-point Gauss-Legendre panels, about two periods of J_0(kρ) each).
/// Against the same rule at 0.2/ρ: within 6e-5 for the soft, three-layer
/// and saturated grounds, 0.5-200 Hz, 1-300 m (Simpson's rule at 0.4/ρ,
/// used before, was within 5e-3 at twice the cost).
const PATH_NODE_SPACING: f64 = 0.8;

/// Height of the lifted path, in units of 1/ρ: δ = 1.5/ρ keeps every pole
/// and branch point at least δ away while J_0 grows only to e^{1.5} along
/// it (chosen with [`PATH_NODE_SPACING`], measured with it).
const PATH_HEIGHT: f64 = 1.5;

/// The layering's kernel difference K − K_top is integrated to
/// max(MODAL_K_FACTOR · ω/c_min, [`LAYER_DECAY_LENGTHS`]/h_1): twice the
/// largest modal wavenumber, beyond which only the evanescent e^{−2kh_1}
/// remains.
const MODAL_K_FACTOR: f64 = 2.0;

/// See [`MODAL_K_FACTOR`]: at k = 10/h_1 the difference has fallen to
/// e^{−20} ≈ 2e-9 of its size near the modes (a bound).
const LAYER_DECAY_LENGTHS: f64 = 10.0;

/// Fewest quadrature steps over [0, k_max] of the lifted path (and of the
/// direct oracle): the step is at most k_max/400.
const MIN_PATH_STEPS: f64 = 400.0;

/// The stretch of the lifted path near its start, up to this many times
/// the largest shear wavenumber, where the path is still close to the axis
/// and the poles and branch points lie.
const NEAR_WAVENUMBERS: f64 = 4.0;

/// Quadrature steps per smallest body-wave wavenumber ω/c_max on that
/// stretch.
const NEAR_STEPS_PER_WAVENUMBER: f64 = 8.0;

/// The direct oracle ([`LayeredGround::displacement_direct`]) integrates to
/// 48 times the largest shear wavenumber: at 12 times the truncated tail was
/// 0.8% of a nearly incompressible layer's field at kr ≈ 140 (measured).
const DIRECT_SHEAR_MULTIPLE: f64 = 48.0;

/// ... and at least to 60/r, some ten periods of J_0(kr) ...
const DIRECT_MIN_KR: f64 = 60.0;

/// ... and to 20/h_1 (the layering's difference down by e^{−40}).
const DIRECT_LAYER_DECAY_LENGTHS: f64 = 20.0;

/// The oracle's steps: 12 per period 2π/r of J_0(kr) ...
const DIRECT_STEPS_PER_PERIOD: f64 = 12.0;

/// ... and a quarter of a modal pole width γk, the widths taken at
/// k = ω/(1.2 c_s) of the half space (the slowest modes' side) ...
const DIRECT_POLE_WIDTH_FRACTION: f64 = 0.25;

/// ... see [`DIRECT_POLE_WIDTH_FRACTION`].
const DIRECT_POLE_SPEED_FACTOR: f64 = 1.2;

/// ... for loss factors of at least 1e-3 (a nearly elastic ground's poles
/// sit on the axis and no step resolves them).
const DIRECT_MIN_LOSS: f64 = 1e-3;

/// The relative accuracy to which [`LayeredGround::velocity_per_force_grid`]
/// interpolates between the bins it computes (measured as it goes).
pub const GRID_TOLERANCE: f64 = 1e-3;

/// Values of the grid below this fraction of its largest (−120 dB) are
/// held to an absolute accuracy of [`GRID_TOLERANCE`] times it, 1e-9 of
/// the largest, not to a relative one: 40 dB below the 80 dB that the
/// plots and heat maps span. A layered field far from the source falls
/// that far at high frequency (the three-layer profile at 100 m: −125 dB
/// at 150 Hz, −153 dB at 190 Hz), where its bins cost the most (1.4-1.6
/// thousand kernel evaluations each), and held to 1e-3 of themselves (at
/// 1e-8) the grid computed 43-53 of every 100 bins at 180-200 Hz, the
/// rounding of an integral that cancels by that much failing the
/// interpolation test. Measured against every bin computed: at 100 m
/// within 2.2e-4 of the value or 1e-6 of the largest; at 500 m up to
/// 1.5e-8 of the largest in bins 120-140 dB below it (a fast body wave
/// aliasing at the test points), far below any plot.
pub const GRID_FLOOR: f64 = 1e-6;

/// The kernel's interpolant along the path: its pieces' last Chebyshev
/// coefficients within this fraction of the kernel's largest value.
pub const KERNEL_TOLERANCE: f64 = 1e-10;

/// A J_0 at a quadrature node costs about this many kernel evaluations of
/// two or three layers (perf: 12% of the time against 80% in the kernel
/// when the kernel is evaluated at every node); counted in
/// [`LayeredGround::kernel_evaluations`], so that a long-range field whose
/// kernel is interpolated is not estimated as nearly free.
pub const J0_COST: f64 = 0.15;

/// The slowest wave of a layered ground (its slowest Rayleigh-like mode)
/// is faster than this fraction of the slowest shear speed (a Rayleigh
/// wave travels at 0.87-0.96 c_s for Poisson's ratios 0-0.5).
const SLOWEST_MODE_FACTOR: f64 = 0.8;

/// The interpolant is used when its starting pieces' points, times this,
/// are fewer than the lifted path's quadrature nodes (its refinement adds
/// about a third; measured on the test profiles).
const INTERPOLANT_MARGIN: f64 = 1.5;

/// The interpolant's tolerance is relative to at least this fraction of
/// the top layer's kernel: with [`KERNEL_TOLERANCE`], the difference
/// K − K_top is resolved to 1e-13 of K_top and no finer (about the
/// rounding of the layer system's elimination; at 1e-6, 1e-16 of K_top,
/// it still chased rounding). A layer of the half space's own material
/// took 65 s a frequency at 2 Hz and 11.8 m without it, each piece halved
/// to its minimum width; 0.4 ms with it (test
/// `layered_green_equals_lamb_for_a_homogeneous_ground`).
const ROUNDING_FLOOR: f64 = 1e-3;

/// An interpolant's piece is not halved below this fraction of the
/// narrowest starting piece.
const MIN_PIECE_FRACTION: f64 = 1e-4;

impl LayeredGround {
    /// The Hankel-transform kernel of the vertical surface displacement per
    /// unit vertical point force: u_z(r) = ∫_0^∞ K(k) J_0(kr) k dk, m/N·m²
    /// (the layer system with the surface load as its right-hand side;
    /// complex speeds c(1 + iγ)). One evaluation; the integrals reuse a
    /// layer system (`SurfaceSystem`) per frequency.
    pub fn surface_kernel(&self, omega: f64, k: Complex64) -> Complex64 {
        SurfaceSystem::new(self, omega).kernel(k)
    }

    /// An upper bound on the kernel evaluations of
    /// [`Self::velocity_per_force_grid`] for n bins up to `f_max_hz` at
    /// distance r (every bin computed; on each of the interpolant's
    /// starting pieces the nodes of `lifted_path_integral` or the
    /// interpolant's points, whichever it uses), with the J_0 of every
    /// quadrature node at [`J0_COST`] of an evaluation: what a layered wave
    /// field will cost, before it is computed. (The grid tabulates the
    /// regular nodes' J_0 once for all bins, so there it is an upper bound
    /// by that much more.)
    pub fn kernel_evaluations(&self, f_max_hz: f64, n: usize, r: f64) -> f64 {
        let Some(first) = self.layers.first() else {
            return 0.0;
        };
        let omega = std::f64::consts::TAU * f_max_hz;
        let layout = self.path_layout(omega, r, first);
        let k_max = layout.k_end;
        let near = NEAR_WAVENUMBERS * NEAR_STEPS_PER_WAVENUMBER * self.max_longitudinal_speed()
            / self.min_shear_speed();
        let quadrature = k_max * r / PATH_NODE_SPACING + MIN_PATH_STEPS + near;
        // Each piece's cheaper way: the interpolant's points (with its
        // refinement) or the nodes on it, and one value a node piece.
        let breaks = self.kernel_breaks(omega, PATH_HEIGHT / r, k_max);
        let plan = self.kernel_plan(&layout, &breaks);
        let kernels = if plan.interpolated.is_empty() {
            quadrature
        } else {
            plan.kernel_evaluations
        };
        n as f64 * (kernels + J0_COST * quadrature)
    }

    /// A wall-clock estimate for that many kernel evaluations on this
    /// machine's threads, s: [`kernel_seconds`] per evaluation (quadratic,
    /// then cubic, in the layer count), over the threads.
    pub fn seconds_for(&self, evaluations: f64) -> f64 {
        let threads = rayon::current_num_threads().max(1) as f64;
        evaluations * kernel_seconds(self.layers.len()) / threads
    }

    /// v_z/F at ω_k = k Δω, k = 0 … n−1, distance r: [`Self::velocity_per_force`]
    /// computed where [`crate::model::adaptive::sample_smooth_high_order`]
    /// needs it (to [`GRID_TOLERANCE`], or of [`GRID_FLOOR`] times the
    /// largest) and interpolated between, on all cores.
    ///
    /// The lifted path's J_0(k(t)r) k dk/dt at its regular nodes (0.8/r
    /// apart, on panels aligned from the origin: the same nodes at every
    /// frequency) is tabulated once for the grid (`PathNodes`) and shared
    /// by every bin: J_0 was a third of the cost at 100 m.
    pub fn velocity_per_force_grid(&self, d_omega: f64, n: usize, r: f64) -> Vec<Complex64> {
        let table = self.path_nodes(d_omega * n.saturating_sub(1) as f64, r);
        crate::model::adaptive::sample_smooth_high_order(
            n,
            d_omega,
            GRID_TOLERANCE,
            GRID_FLOOR,
            |w| {
                if w == 0.0 {
                    return Complex64::new(0.0, 0.0);
                }
                -Complex64::new(0.0, w) * self.displacement_with(w, r, table.as_ref())
            },
        )
    }

    /// The table of the lifted path's regular nodes at distance r up to the
    /// end of the path at `omega_max` (`None` where the path has no regular
    /// part: close to the source, or with no layer).
    fn path_nodes(&self, omega_max: f64, r: f64) -> Option<PathNodes> {
        let first = self.layers.first()?;
        let layout = self.path_layout(omega_max, r, first);
        let h = layout.panel?;
        let delta = PATH_HEIGHT / r;
        let panels = (layout.k_end / h).round() as usize;
        let nodes = (0..panels)
            .map(|p| {
                gauss_legendre_nodes(p as f64 * h, (p + 1) as f64 * h).map(|(t, w)| {
                    let (k, dk_dt) = lifted_path(t, delta);
                    (t, k, crate::model::hankel::j0(k * r) * k * dk_dt * w)
                })
            })
            .collect();
        Some(PathNodes { panel: h, nodes })
    }

    /// v_z/F at (ω, r), (m/s)/N: iω u_z/F with `lamb`'s sign (zero at ω = 0).
    pub fn velocity_per_force(&self, omega: f64, r: f64) -> Complex64 {
        if omega == 0.0 {
            return Complex64::new(0.0, 0.0);
        }
        -Complex64::new(0.0, omega) * self.displacement_per_force(omega, r)
    }

    /// u_z/F at (ω, r), m/N: the half space of the top material by Lamb's
    /// contour method ([`crate::model::lamb`]), plus the integral of what the
    /// layering changes, K(k) − K_top(k), along a path just above the real
    /// axis (`lifted_path_integral`). That difference dies away like
    /// e^{−2k h_1} beyond the modal wavenumbers, so the integral stops at
    /// max(2 ω/c_min, 10/h_1). Equal to [`Self::displacement_direct`]
    /// (tested) and several times faster.
    ///
    /// The kernel difference is evaluated on a piecewise Chebyshev
    /// interpolant along the path ([`super::interpolant`]; pieces about as
    /// wide as the poles' distance from the path, γk/2 + δ, refined to
    /// [`KERNEL_TOLERANCE`]) and J_0 at every quadrature node, on each
    /// piece where that needs fewer kernel evaluations than the nodes on it
    /// (`kernel_plan`: below the body waves, in the evanescent tail, and in
    /// the band of the modes where γk/2 + δ is wide against the nodes'
    /// spacing 0.8/r), the kernel at every node on the others. Equal to
    /// [`Self::displacement_per_force_every_node`] to 1e-6 of the field
    /// plus 1e-8 of the largest field at that distance over frequency
    /// (tested; worst seen 4e-12 of the largest), with the kernel evaluated
    /// about 3 times less often at 500 m.
    pub fn displacement_per_force(&self, omega: f64, r: f64) -> Complex64 {
        self.displacement_with(omega, r, None)
    }

    /// [`Self::displacement_per_force`] with the regular nodes' J_0 from
    /// `table` where it has them (the same values).
    fn displacement_with(&self, omega: f64, r: f64, table: Option<&PathNodes>) -> Complex64 {
        let Some(first) = self.layers.first() else {
            return crate::model::lamb::LambGreen::new(&self.half_space)
                .displacement_per_force(omega, r);
        };
        let layout = self.path_layout(omega, r, first);
        let k_max = layout.k_end;
        let delta = PATH_HEIGHT / r;
        let breaks = self.kernel_breaks(omega, delta, k_max);
        let plan = self.kernel_plan(&layout, &breaks);
        let mut system = SurfaceSystem::new(self, omega);
        let top = HomogeneousKernel::new(&first.material, omega);
        if plan.interpolated.is_empty() {
            let difference =
                self.lifted_path_integral(&layout, r, table, |_, k| system.kernel(k) - top.at(k));
            return crate::model::lamb::LambGreen::new(&first.material)
                .displacement_per_force(omega, r)
                + difference;
        }
        let mut kernel_at = |k: Complex64| system.kernel(k) - top.at(k);
        let mut kernel = |t: f64| kernel_at(lifted_path(t, delta).0);
        // The kernel's size where it is evaluated at the nodes (one value a
        // piece): the interpolated pieces' tolerance is relative to the
        // largest anywhere, as when every piece was interpolated.
        // Floored at ROUNDING_FLOOR of the top layer's own kernel: a
        // difference at the rounding of the kernels (a layer of the half
        // space's own material) is not resolved further, where refining it
        // would halve every piece down to its minimum width.
        let floor = breaks
            .windows(2)
            .map(|w| top.at(lifted_path(0.5 * (w[0] + w[1]), delta).0).norm())
            .fold(0.0, f64::max)
            * ROUNDING_FLOOR;
        let scale = plan
            .direct
            .iter()
            .map(|&(a, b)| kernel(0.5 * (a + b)).norm())
            .fold(floor, f64::max);
        let width = breaks
            .windows(2)
            .map(|w| w[1] - w[0])
            .fold(f64::INFINITY, f64::min);
        let interp = Interpolant::on_spans(
            &mut kernel,
            &plan.interpolated,
            scale,
            KERNEL_TOLERANCE,
            MIN_PIECE_FRACTION * width,
        );
        let mut hint = 0;
        let difference = self.lifted_path_integral(&layout, r, table, |t, k| {
            interp.get(t, &mut hint).unwrap_or_else(|| kernel_at(k))
        });
        crate::model::lamb::LambGreen::new(&first.material).displacement_per_force(omega, r)
            + difference
    }

    /// [`Self::displacement_per_force`] with the kernel evaluated at every
    /// quadrature node of the lifted path: its oracle.
    pub fn displacement_per_force_every_node(&self, omega: f64, r: f64) -> Complex64 {
        let Some(first) = self.layers.first() else {
            return crate::model::lamb::LambGreen::new(&self.half_space)
                .displacement_per_force(omega, r);
        };
        let layout = self.path_layout(omega, r, first);
        let mut system = SurfaceSystem::new(self, omega);
        let top = HomogeneousKernel::new(&first.material, omega);
        let difference =
            self.lifted_path_integral(&layout, r, None, |_, k| system.kernel(k) - top.at(k));
        crate::model::lamb::LambGreen::new(&first.material).displacement_per_force(omega, r)
            + difference
    }

    /// Where the kernel's interpolant starts its pieces along the path
    /// parameter t ∈ [0, k_max]: a quarter of the smallest body-wave
    /// wavenumber ω/c_max apart below it; from there to past the slowest
    /// modes (ω/(0.8 c_min), where every pole and branch point lies) about
    /// their distance from the path apart, γ_min k/2 + δ; beyond, in the
    /// evanescent tail, widening by half each piece.
    fn kernel_breaks(&self, omega: f64, delta: f64, k_max: f64) -> Vec<f64> {
        let gamma = self
            .layers
            .iter()
            .map(|l| l.material.loss_factor())
            .fold(self.half_space.loss_factor(), f64::min)
            .max(DIRECT_MIN_LOSS);
        let k_lo = (omega / self.max_longitudinal_speed()).min(k_max);
        let k_hi = (omega / (SLOWEST_MODE_FACTOR * self.min_shear_speed())).clamp(k_lo, k_max);
        let width = |k: f64| 0.5 * gamma * k + delta;
        let mut breaks = vec![0.0];
        let mut t = 0.0;
        while t < k_max {
            let w = if t < k_lo {
                0.25 * k_lo
            } else if t < k_hi {
                width(t)
            } else {
                (0.5 * (t - k_hi)).max(width(k_hi))
            };
            t = (t + w.max(1e-12 * k_max)).min(k_max);
            breaks.push(t);
        }
        breaks
    }

    /// Which of the interpolant's starting pieces (between `breaks`) to
    /// interpolate: those on which its points, with its refinement
    /// ([`INTERPOLANT_MARGIN`]), are fewer than the lifted path's
    /// quadrature nodes; on the others the kernel is evaluated at every
    /// node. Near the source, and at every distance in the band of the
    /// modes at low frequency (where the poles' distance from the path,
    /// γk/2 + δ, is about the nodes' spacing), that is every node; in the
    /// evanescent tail and below the body waves it is the interpolant.
    fn kernel_plan(&self, layout: &PathLayout, breaks: &[f64]) -> KernelPlan {
        let (t_near, near_step, step) = (layout.t_near, layout.near_step, layout.step);
        // Nodes of the quadrature on [a, b] (the two step sizes' share).
        let nodes = |a: f64, b: f64| {
            let near = (b.min(t_near) - a).max(0.0);
            let far = (b - a.max(t_near)).max(0.0);
            near / near_step + far / step
        };
        let cost = INTERPOLANT_MARGIN * super::interpolant::POINTS as f64;
        let mut plan = KernelPlan {
            interpolated: Vec::new(),
            direct: Vec::new(),
            kernel_evaluations: 0.0,
        };
        for w in breaks.windows(2) {
            let (a, b) = (w[0], w[1]);
            let n = nodes(a, b);
            if cost < n {
                plan.interpolated.push((a, b));
                plan.kernel_evaluations += cost;
            } else {
                // Consecutive node pieces as one (one value each for the
                // scale).
                match plan.direct.last_mut() {
                    Some(last) if last.1 == a => last.1 = b,
                    _ => {
                        plan.direct.push((a, b));
                        plan.kernel_evaluations += 1.0;
                    }
                }
                plan.kernel_evaluations += n;
            }
        }
        plan
    }

    /// The lifted path's quadrature at (ω, r): up to t_near the finer near
    /// step, then the step 0.8/r (see `lifted_path_integral`); where that
    /// step is 0.8/r (not limited by k_max/400: far enough from the
    /// source), the panels beyond the near stretch are aligned on whole
    /// multiples of their width from the origin, the same at every
    /// frequency, and the path ends on a whole panel (past
    /// `difference_k_max` by less than one: the kernel difference there is
    /// below e^{−20} of its size).
    fn path_layout(&self, omega: f64, r: f64, first: &super::Layer) -> PathLayout {
        let delta = PATH_HEIGHT / r;
        let k_max = self.difference_k_max(omega, first);
        let regular = PATH_NODE_SPACING / r;
        let step = regular.min(k_max / MIN_PATH_STEPS);
        let k_small = omega / self.max_longitudinal_speed();
        let t_near = (NEAR_WAVENUMBERS * omega / self.min_shear_speed() + delta).min(k_max);
        let near_step = step.min(k_small / NEAR_STEPS_PER_WAVENUMBER);
        let mut layout = PathLayout {
            k_end: k_max,
            t_near,
            near_step,
            step,
            panel: None,
        };
        if step == regular {
            let h = GL_POINTS * step;
            if near_step == step {
                layout.t_near = 0.0;
            }
            layout.k_end = (k_max / h).ceil().max(1.0) * h;
            layout.panel = Some(h);
        }
        layout
    }

    /// Where the integral of K − K_top stops: max(2 ω/c_min, 10/h_1)
    /// ([`MODAL_K_FACTOR`], [`LAYER_DECAY_LENGTHS`]).
    fn difference_k_max(&self, omega: f64, first: &super::Layer) -> f64 {
        (MODAL_K_FACTOR * omega / self.min_shear_speed())
            .max(LAYER_DECAY_LENGTHS / first.thickness_m)
    }

    /// ∫_0^{k_max} kernel(k) J_0(kr) k dk along a path lifted above the real
    /// axis, k(t) = t + iδ(1 − e^{−t/δ}), δ = 1.5/r, by Gauss-Legendre
    /// panels in t.
    /// The kernel's modal poles and branch points lie below the axis (losses
    /// in the e^{+iωt} convention), so by Cauchy the lifted path gives the
    /// same integral (the short closing segment at k_max, where the kernel
    /// difference has died away, is neglected), and along it the integrand
    /// stays at least δ from every singularity: nodes
    /// [`PATH_NODE_SPACING`]/r apart resolve it
    /// whatever the loss factor, and its value varies smoothly with ω. J_0
    /// grows only to e^{δr} = e^{1.5} along the path.
    fn lifted_path_integral(
        &self,
        layout: &PathLayout,
        r: f64,
        table: Option<&PathNodes>,
        mut kernel: impl FnMut(f64, Complex64) -> Complex64,
    ) -> Complex64 {
        let delta = PATH_HEIGHT / r;
        let f = |t: f64, kernel: &mut dyn FnMut(f64, Complex64) -> Complex64| {
            if t == 0.0 {
                return Complex64::new(0.0, 0.0);
            }
            let (k, dk_dt) = lifted_path(t, delta);
            #[cfg(test)]
            super::tests::J0_CALLS.with(|c| c.set(c.get() + 1));
            kernel(t, k) * crate::model::hankel::j0(k * r) * k * dk_dt
        };
        // Near its start the path is only about t above the axis, so up to
        // a few times the largest body-wave wavenumber (where the poles and
        // branch points are) the steps also follow the smallest of those
        // wavenumbers, ω/c_max.
        let near =
            gauss_legendre_panels(|t| f(t, &mut kernel), 0.0, layout.t_near, layout.near_step);
        let Some(h) = layout.panel else {
            return near
                + gauss_legendre_panels(
                    |t| f(t, &mut kernel),
                    layout.t_near,
                    layout.k_end,
                    layout.step,
                );
        };
        // The regular panels, whole multiples of h from the origin (the
        // first one beyond the near stretch shortened to start there).
        let first = (layout.t_near / h).floor() as usize;
        let last = (layout.k_end / h).round() as usize;
        let mut sum = near;
        for p in first..last {
            let (a, b) = ((p as f64 * h).max(layout.t_near), (p + 1) as f64 * h);
            match table
                .and_then(|tab| tab.panel(p, h))
                .filter(|_| a == p as f64 * h)
            {
                Some(nodes) => {
                    for &(t, k, c) in nodes {
                        sum += kernel(t, k) * c;
                    }
                }
                None => sum += gauss_legendre(|t| f(t, &mut kernel), a, b),
            }
        }
        sum
    }

    /// u_z/F at (ω, r), m/N, by integrating the kernel along the real k
    /// axis (Simpson) with the top material's static asymptote a/k taken
    /// out and added back exactly (∫ a J_0(kr) dk = a/r), up to 48 times the
    /// largest shear wavenumber (and at least 20/h_1 and 60/r; at 12 times
    /// the truncated tail was 0.8% of a nearly incompressible layer's field
    /// at kr ≈ 140), on steps that resolve J_0(kr) and the modal poles: the
    /// slow, direct form, the oracle of [`Self::displacement_per_force`].
    /// Valid for loss factors of 1e-3 and more (the steps follow pole
    /// widths γk no finer than that; a nearly elastic ground's poles sit
    /// on the axis and this sum misses them).
    pub fn displacement_direct(&self, omega: f64, r: f64) -> Complex64 {
        let top = self.layers.first().map_or(self.half_space, |l| l.material);
        let m = LossyMedium::of(&top, omega);
        let (kp2, ks2) = (m.kp2_over_w2 * omega * omega, m.ks2_over_w2 * omega * omega);
        // Large k: K → k_s²/(2(k_p² − k_s²))/(2πμ) · (1/k) in the top material.
        let a_static = ks2 / (2.0 * (kp2 - ks2)) / (2.0 * std::f64::consts::PI * m.mu);
        let k_s_max = omega / self.min_shear_speed();
        let gamma = self
            .layers
            .iter()
            .map(|l| l.material.loss_factor())
            .fold(self.half_space.loss_factor(), f64::min)
            .max(DIRECT_MIN_LOSS);
        // Beyond the modal wavenumbers the kernel still differs from the top
        // material's a/k until the first interface is many decay lengths
        // deep (k h_1 ≫ 1).
        let k_layers = self
            .layers
            .first()
            .map_or(0.0, |l| DIRECT_LAYER_DECAY_LENGTHS / l.thickness_m);
        let k_max = (DIRECT_SHEAR_MULTIPLE * k_s_max)
            .max(DIRECT_MIN_KR / r)
            .max(k_layers);
        let dk = (std::f64::consts::TAU / (DIRECT_STEPS_PER_PERIOD * r))
            .min(
                DIRECT_POLE_WIDTH_FRACTION * gamma * omega
                    / (self.half_space.shear_speed() * DIRECT_POLE_SPEED_FACTOR),
            )
            .min(k_max / MIN_PATH_STEPS);
        let n = ((k_max / dk).ceil() as usize).div_ceil(2) * 2;
        let h = k_max / n as f64;
        let mut system = SurfaceSystem::new(self, omega);
        let mut f = |j: usize| {
            let k = j as f64 * h;
            if k == 0.0 {
                return -a_static;
            }
            (system.kernel(Complex64::new(k, 0.0)) - a_static / k)
                * crate::model::hankel::h0_2(Complex64::new(k * r, 0.0)).re
                * k
        };
        let mut sum = f(0) + f(n);
        for j in 1..n {
            sum += f(j) * if j % 2 == 1 { 4.0 } else { 2.0 };
        }
        sum * h / 3.0 + a_static / r
    }
}

/// Points of the Gauss-Legendre rule a panel.
const GL_POINTS: f64 = 16.0;

/// The lifted path's quadrature at one (ω, r)
/// ([`LayeredGround::path_layout`]).
struct PathLayout {
    /// Where the path ends (k_max, or past it to a whole panel).
    k_end: f64,
    /// The near stretch [0, t_near] and its step.
    t_near: f64,
    near_step: f64,
    /// The step beyond it.
    step: f64,
    /// The width of the regular panels, aligned from the origin (`None`
    /// close to the source, where the step follows k_max).
    panel: Option<f64>,
}

/// The lifted path's regular nodes at one distance r: each panel's 16
/// (t, k(t), w J_0(k r) k dk/dt), w the Gauss-Legendre weight, for the
/// panels [p h, (p + 1) h] from the origin (the same at every frequency).
struct PathNodes {
    panel: f64,
    nodes: Vec<[(f64, Complex64, Complex64); 16]>,
}

impl PathNodes {
    /// Panel p of width h, if tabulated.
    fn panel(&self, p: usize, h: f64) -> Option<&[(f64, Complex64, Complex64); 16]> {
        (h == self.panel).then(|| self.nodes.get(p)).flatten()
    }
}

/// How the kernel is evaluated along the path at one (ω, r)
/// ([`LayeredGround::kernel_plan`]).
struct KernelPlan {
    /// Spans on the interpolant.
    interpolated: Vec<(f64, f64)>,
    /// Spans with the kernel at every node.
    direct: Vec<(f64, f64)>,
    /// The kernel evaluations expected.
    kernel_evaluations: f64,
}

/// The lifted path k(t) = t + iδ(1 − e^{−t/δ}) and dk/dt.
fn lifted_path(t: f64, delta: f64) -> (Complex64, Complex64) {
    let rise = (-t / delta).exp();
    (
        Complex64::new(t, delta * (1.0 - rise)),
        Complex64::new(1.0, rise),
    )
}

/// The kernel of a homogeneous half space in closed form, Lamb's integrand
/// k_t² ν_l / (F(k) 2πμ′) with complex speeds and modulus: equal to
/// `surface_kernel` with no layers (tested), at a fraction of its cost.
pub(super) struct HomogeneousKernel {
    kl2: Complex64,
    kt2: Complex64,
    two_pi_mu: Complex64,
}

impl HomogeneousKernel {
    pub(super) fn new(g: &Ground, omega: f64) -> Self {
        let m = LossyMedium::of(g, omega);
        let w2 = omega * omega;
        HomogeneousKernel {
            kl2: m.kp2_over_w2 * w2,
            kt2: m.ks2_over_w2 * w2,
            two_pi_mu: 2.0 * std::f64::consts::PI * m.mu,
        }
    }

    pub(super) fn at(&self, k: Complex64) -> Complex64 {
        let (nl, nt) = (
            principal_sqrt(k * k - self.kl2),
            principal_sqrt(k * k - self.kt2),
        );
        lamb_integrand(k, self.kt2, nl, nt, self.two_pi_mu)
    }
}

#[cfg(test)]
mod tests {
    use num_complex::Complex64;

    /// The grid's table of the regular nodes' J_0 gives the field computed
    /// node by node, to rounding: the same nodes and weights, summed in
    /// another order, within 1e-10 of the field plus 1e-12 of the largest
    /// field at that distance (the sum cancels: at 137 Hz and 100 m the
    /// field is 1e-6 of the largest and the two differ by 5e-10 of it), on
    /// the three-layer profile from 1 to 200 Hz, 30-500 m (at 11.8 m the
    /// path has no regular part and no table).
    #[test]
    fn tabulated_nodes_give_the_field_node_by_node() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
        let path = dir.join("three_layers.toml");
        let (g, _) = crate::config::load_ground(path.to_str().unwrap()).unwrap();
        let lg = g.site.layered_ground();
        let w_max = std::f64::consts::TAU * 200.0;
        assert!(lg.path_nodes(w_max, 11.8).is_none());
        for r in [30.0, 100.0, 500.0] {
            let table = lg.path_nodes(w_max, r).expect("a regular part");
            let pairs: Vec<(f64, Complex64, Complex64)> = [1.0, 3.3, 23.1, 61.0, 137.0, 200.0]
                .iter()
                .map(|&f| {
                    let w = std::f64::consts::TAU * f;
                    (
                        f,
                        lg.displacement_with(w, r, Some(&table)),
                        lg.displacement_with(w, r, None),
                    )
                })
                .collect();
            let scale = pairs.iter().map(|p| p.2.norm()).fold(0.0, f64::max);
            for (f, a, b) in pairs {
                assert!(
                    (a - b).norm() <= 1e-10 * b.norm() + 1e-12 * scale,
                    "{f} Hz, {r} m: {a} vs {b}"
                );
            }
        }
    }

    /// The interpolated kernel gives the every-node integral to 1e-7 of
    /// the field on the test profiles (soft, three-layer, strong contrast,
    /// thin over thick, velocity inversion), 1-200 Hz, 2-500 m.
    #[test]
    fn interpolated_kernel_equals_every_node() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
        for name in [
            "soft_layer",
            "three_layers",
            "strong_contrast",
            "thin_over_thick",
            "velocity_inversion",
        ] {
            let path = dir.join(format!("{name}.toml"));
            let (g, _) = crate::config::load_ground(path.to_str().unwrap()).unwrap();
            let lg = g.site.layered_ground();
            for r in [2.0, 11.8, 100.0, 500.0] {
                let pairs: Vec<(f64, Complex64, Complex64)> = [1.0, 7.3, 23.1, 61.0, 137.0, 200.0]
                    .iter()
                    .map(|&f| {
                        let w = std::f64::consts::TAU * f;
                        (
                            f,
                            lg.displacement_per_force(w, r),
                            lg.displacement_per_force_every_node(w, r),
                        )
                    })
                    .collect();
                let scale = pairs.iter().map(|p| p.2.norm()).fold(0.0, f64::max);
                for (f, fast, slow) in pairs {
                    let err = (fast - slow).norm();
                    eprintln!(
                        "{name} {f} Hz {r} m: rel {:e} of field, {:e} of largest",
                        err / slow.norm(),
                        err / scale
                    );
                    assert!(
                        err < 1e-6 * slow.norm() + 1e-8 * scale,
                        "{name} {f} Hz {r} m: {:e}",
                        err / slow.norm()
                    );
                }
            }
        }
    }
}
