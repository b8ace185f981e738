//! Every tolerance with which the integration tests compare seisig to a
//! reference: an independent code's stored output (tests/data/*.md say
//! which tool and version made each file), an independent implementation
//! written in the tests, or a number the paper states.
//!
//! Each bound is 3-10x the accuracy observed (the largest error over the
//! test's points, which the test prints: `cargo test --test integration --
//! --nocapture 2>&1 | grep observed:`), not the acceptance bar of the issue
//! that asked for the comparison, so that a change which loses accuracy
//! fails a test long before it would fail a user. Where a bound is instead
//! a property of the reference (its own precision), a requirement, or a
//! statement of the paper, its comment says so. The observed values were
//! measured on x86_64 Linux with the references as stored.

/// disba 0.7.0 (python 3.11.7, numpy 2.4.6; Dunkin's delta matrix,
/// `dc = 0.0001`, its root tolerance 1e-6; tests/data/dispersion_disba.md
/// and dispersion_disba_wide.md): the fundamental Rayleigh mode, relative,
/// at every stored frequency of the eight profiles. Observed 9.6e-7
/// (issue11_site; 7.3e-7 to 9.0e-7 on the others; disba at a 5x finer
/// step agrees with itself to 1.6e-6). 5x observed. (Was 5e-3 in
/// layered.rs and 1e-4 in dispersion.rs, issue 11's acceptance bar.)
pub const DISBA_PHASE_VELOCITY_REL: f64 = 5e-6;

/// pygrt-kit 0.18.0 (tests/data/full_wave_pygrt.md): a point is used only
/// where the reference's two accuracy settings agree to this (relative);
/// below it, in the far, lossy, high-frequency corner, its values scatter
/// by orders of magnitude. A property of the reference, not a tolerance of
/// seisig: it bounds the reference's own error at the points used.
pub const PYGRT_CONVERGED: f64 = 2e-3;

/// pygrt-kit 0.18.0 (python 3.11.7, numpy 2.4.6, obspy 1.5.1;
/// tests/data/full_wave_pygrt.md): the full-wave u_z/F of a half space
/// (complex, relative; |v_z/F| too), every converged point, 1-200 Hz at
/// 11.8, 30 and 100 m. Observed: sand γ = 0.05 5.5e-4, sand γ = 0.001
/// 9.2e-4, wet clay (σ = 0.45) 5.8e-4; constant Q (q_sand, Q_p = 20,
/// Q_s = 10; tests/data/full_wave_q_pygrt.md) median 1.2e-5, worst 7.2e-4.
/// 5.5x the worst (and above
/// [`PYGRT_CONVERGED`], the reference's own spread). (Was 2e-2.)
pub const PYGRT_HALF_SPACE_REL: f64 = 5e-3;

/// pygrt-kit 0.18.0 as [`PYGRT_HALF_SPACE_REL`], for the layered grounds.
/// Observed: soft_layer 5.4e-4, three_layers 1.5e-3, saturated_layer
/// (σ = 0.48) 4.2e-3 at 1.5 Hz, 11.8 m; constant Q (q_layers) median
/// 2.4e-5, worst 1.3e-3. 3.5x the worst. (Was 2e-2.)
pub const PYGRT_LAYERED_REL: f64 = 1.5e-2;

/// Eq 11's far-field Rayleigh wave against pygrt-kit's full wave field
/// (tests/data/full_wave_pygrt.md), nearly elastic sand, k_R ρ > 60.
/// Observed 1.96e-2: this is the physics (the near-field terms Eq 11
/// leaves out, decaying as 1/(k_R ρ)), not a numerical error, and the
/// test states where Eq 11 is good to 2%; a bound 3x looser would state
/// less. Kept at the statement.
pub const EQ11_FAR_FIELD_VS_PYGRT_REL: f64 = 2e-2;

/// scipy 1.17.1 `scipy.signal.welch` (numpy 2.4.6; tests/data/welch_scipy.md):
/// the PSD at every bin, relative. Observed 1.5e-15 (a few ulps). 6.8x.
/// (Was 1e-9.)
pub const SCIPY_WELCH_REL: f64 = 1e-14;

/// The Welch peak of the test signal (tests/data/welch_scipy.md's LCG
/// signal) against its analytic level (A²/2)(2N/3)/f_s, relative: the
/// noise in that bin. Observed 5.3e-3. 3.8x. (Was 5e-2.)
pub const WELCH_PEAK_REL: f64 = 2e-2;

/// The median Welch noise floor of the same signal against its analytic
/// level 2σ²/f_s, relative. Observed 1.3e-2. 3.8x. (Was 0.15.)
pub const WELCH_FLOOR_REL: f64 = 5e-2;

/// Issue 11's acceptance bar for the exact oracle (tests/integration/exact.rs:
/// the paper's Eqs 1, 2, 6, 7, 10, 11 written independently in the test):
/// every column within this share of its maximum...
pub const ISSUE11_OF_MAX: f64 = 1e-3;
/// ...plus this share of the local value. The bar, asserted alongside
/// [`ORACLE_REL`], which is the tolerance.
pub const ISSUE11_OF_VALUE: f64 = 1e-2;

/// The exact oracle of tests/integration/exact.rs: every column of the
/// default path within this share of the column's maximum, on the issue's
/// reproducers, the CSVs, the figures and 96 random scenarios per run.
/// Observed 5.0e-12 at most (velocity, random scenarios, worst of eight
/// runs; 1.3e-13 on the figures). 10x. (Was 1e-7.)
pub const ORACLE_REL: f64 = 5e-11;

/// The lift-off ratio against a time-domain RK4 integration of Eq 3 with
/// the half-sine profile (tests/integration/exact.rs), relative. Observed
/// 7.4e-4 at 2.5 m/s (2.3e-6 at 3.9 m/s). 6.7x.
pub const LIFT_OFF_VS_RK4_REL: f64 = 5e-3;

/// Fig 8 is Fig 6 squared, from the figures' CSVs. Observed 2.2e-16 (one
/// ulp). 4.5x. (Was 1e-12.)
pub const FIG8_SQUARE_REL: f64 = 1e-15;

/// Fig 9's two loss factors differ by e^{−Δγ k_R ρ}, relative. Observed
/// 6.2e-15. 8x. (Was 1e-9.)
pub const FIG9_LOSS_RATIO_REL: f64 = 5e-14;

/// `figures --green full`: the velocity figures' full/Eq 11 ratio (the
/// adaptive grid's interpolation) against `LambGreen` over `RayleighGreen`
/// computed at the bin, relative. Observed 3.0e-5 (Figs 6 and 7). 6.6x.
/// (Was 2e-3, twice the sampler's own `GRID_TOLERANCE`.)
pub const FULL_WAVE_FIGURE_REL: f64 = 2e-4;

/// Issue 2: a peak within this of a frequency the paper states (Section
/// 2.2: 23.1, 5.9 and 156 Hz, to three digits; bins are 0.1 Hz apart), Hz.
/// Observed 0.3 Hz (Leopard 1's velocity and multi-axle force peak at
/// 23.4 Hz, pulled within the track line's main lobe by the axle sum; its
/// single-axle force at 23.0 Hz, Fuchs at 156.0 Hz). A comparison with the
/// paper's rounded statements, kept at issue 2's bar.
pub const PEAK_TOL_HZ: f64 = 0.5;

/// Issue 2 / PHYSICS.md: Eq 2 by FFT within this share of the spectrum's
/// maximum of the closed form, and the FFT pipeline's |v_z| within it of
/// the closed form's. A requirement: the automatic sample rate is chosen
/// to meet it for any sensible vehicle (and a coarse rate fails it), so
/// the bound is the requirement, not 3-10x an observation. Observed
/// 8.0e-4 at pulse rates of 250-400 Hz, 1.2e-4 (Leopard 1) and 2.5e-4
/// (Fuchs) on the paper's cases, 5.7e-4 for the Fuchs FFT pipeline's |v_z|.
pub const FFT_REL_TOL: f64 = 1e-3;
