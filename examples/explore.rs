use seisig::config::*;
use seisig::model::*;
use seisig::model::pipeline::Transform;
fn main() {
    for v in ["leopard1", "fuchs"] {
        let (veh, _) = load_vehicle(v).unwrap();
        let (g, _) = load_ground("sand").unwrap();
        let mut sc = Scenario { vehicle: veh, ground: g.ground, range_m: 11.8, rayleigh: RayleighSpeed::Paper, grid: Grid::default(), transform: Transform::Fft };
        for fs in [None, Some(1000.0), Some(2000.0), Some(5000.0), Some(10000.0)] {
            sc.grid.sample_rate_hz = fs;
            sc.transform = Transform::Fft;
            let a = sc.compute().unwrap();
            sc.transform = Transform::Exact;
            let b = sc.compute().unwrap();
            let max = b.track_input.iter().map(|x| x.norm()).fold(0.0, f64::max);
            let err = a.track_input.iter().zip(&b.track_input).map(|(x, y)| (x - y).norm()).fold(0.0, f64::max);
            println!("{v} fs={:?} plan={:?} rel err {:.2e}", fs, a.sampling.map(|p| (p.sample_rate_hz, p.fft_len, p.tail_s)), err / max);
        }
        sc.transform = Transform::Exact;
        sc.grid.sample_rate_hz = None;
        let b = sc.compute().unwrap();
        let d = b.derived;
        println!("{d:?}");
        let ex = seisig::peaks::Explainers::for_vehicle(&sc.vehicle, 0.5, 0.1, 200.0); println!("{:?}", ex.wheelbase_orders); let _ = d;
        for (name, col) in [("zr", &b.track_input), ("ft", &b.force_axle), ("fz", &b.force_vehicle), ("vz", &b.velocity)] {
            let m = Spectrum::magnitudes(col);
            let p = seisig::peaks::labelled_peaks(&b.frequency_hz, &m, &ex, 0.02, 12);
            println!("{name}:");
            for q in p { println!("   {:7.1} Hz {:.3e} prom {:.3e} {:?}", q.frequency_hz, q.amplitude, q.prominence, q.label); }
        }
    }
}
