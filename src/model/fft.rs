//! One home for the crate's FFT plans: a thread-local real-FFT planner
//! (RustFFT's, through realfft) that every transform asks for its plan, so
//! a size is planned once per thread whoever needs it (planning costs more
//! than a transform). The plans are the planner's choice for each length
//! alone, so a cached plan gives the same numbers as a fresh one.
//!
//! Conventions (RustFFT's, unnormalised): forward X_k = Σ_j x_j e^{−2πijk/N},
//! k = 0 … N/2; inverse x_j = Σ_k X_k e^{2πijk/N} (no 1/N).

use std::cell::RefCell;
use std::sync::Arc;

use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::{Fft, FftPlanner};

thread_local! {
    /// Plans cached by size and direction.
    static PLANNER: RefCell<RealFftPlanner<f64>> = RefCell::new(RealFftPlanner::new());
    /// Complex plans (the identifier's basebands), cached by size.
    static COMPLEX: RefCell<FftPlanner<f64>> = RefCell::new(FftPlanner::new());
}

/// This thread's forward real FFT of length n (planned on first use).
pub fn forward(n: usize) -> Arc<dyn RealToComplex<f64>> {
    PLANNER.with(|p| p.borrow_mut().plan_fft_forward(n))
}

/// This thread's inverse real FFT of length n (planned on first use).
pub fn inverse(n: usize) -> Arc<dyn ComplexToReal<f64>> {
    PLANNER.with(|p| p.borrow_mut().plan_fft_inverse(n))
}

/// This thread's forward complex FFT of length n (planned on first use;
/// X_k = Σ_j x_j e^{−2πijk/N}).
pub fn complex_forward(n: usize) -> Arc<dyn Fft<f64>> {
    COMPLEX.with(|p| p.borrow_mut().plan_fft_forward(n))
}

/// This thread's inverse complex FFT of length n (planned on first use;
/// unnormalised, x_j = Σ_k X_k e^{2πijk/N}).
pub fn complex_inverse(n: usize) -> Arc<dyn Fft<f64>> {
    COMPLEX.with(|p| p.borrow_mut().plan_fft_inverse(n))
}
