//! Benchmarks of the pipeline (divan). Run with `cargo bench`; the figures
//! are recorded in README.md's performance section.

use seisig::figures::paper_scenario;
use seisig::model::pipeline::Transform;
use seisig::model::track_input::{FftTransform, TrackInput};

fn main() {
    divan::main();
}

/// One Leopard 1 spectrum, 0-200 Hz at 0.1 Hz, T = 0.5 s, all stages.
#[divan::bench(args = ["leopard1", "fuchs"])]
fn spectrum_fft(vehicle: &str) -> usize {
    let (sc, _) = paper_scenario(vehicle).unwrap();
    divan::black_box(&sc).compute().unwrap().velocity.len()
}

/// The same through the closed form of Eq 2.
#[divan::bench(args = ["leopard1", "fuchs"])]
fn spectrum_exact(vehicle: &str) -> usize {
    let (mut sc, _) = paper_scenario(vehicle).unwrap();
    sc.transform = Transform::Exact;
    divan::black_box(&sc).compute().unwrap().velocity.len()
}

/// Eq 2 alone by FFT with a plan made once.
#[divan::bench(args = ["leopard1", "fuchs"])]
fn track_input_fft_planned(bencher: divan::Bencher, vehicle: &str) {
    let (sc, _) = paper_scenario(vehicle).unwrap();
    let (plan, _) = sc.sampling_plan().unwrap();
    let mut fft = FftTransform::new(plan);
    let track = TrackInput::new(&sc.vehicle.profile, sc.vehicle.speed_m_s, sc.grid.window_s);
    bencher.bench_local(|| fft.transform(divan::black_box(&track), 2001).len());
}
