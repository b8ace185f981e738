use seisig::figures::paper_scenario;
use seisig::signal::*;
fn main() {
    let (mut sc, _) = paper_scenario("leopard1").unwrap();
    sc.rayleigh = seisig::model::RayleighSpeed::Exact;
    let r = stationary(&sc, 10.0, 2000.0, Some(0.5)).unwrap();
    let x = transform(&r);
    let mut s2 = sc.clone(); s2.transform = seisig::model::pipeline::Transform::Exact; s2.grid.df_hz = 0.1;
    let core = s2.compute().unwrap();
    let mut worst: f64 = 0.0; let max = core.velocity.iter().map(|v| v.norm()).fold(0.0, f64::max);
    for k in 0..2001 { worst = worst.max((x[k].norm() - core.velocity[k].norm()).abs()); }
    println!("round trip worst {:.3e} of max {:.3e}", worst, max);
    let t0 = std::time::Instant::now();
    let mut sc3 = sc.clone(); sc3.vehicle = sc3.vehicle.with_speed(10.0).unwrap(); sc3.ground = sc3.ground.with_loss_factor(0.01).unwrap();
    let p = pass_by(&sc3, &PassBy::new(10.0, -100.0, 100.0).unwrap(), 2000.0).unwrap();
    println!("pass-by {} samples in {:?}", p.samples.len(), t0.elapsed());
    let c_r = sc.ground.wave_speeds(sc.rayleigh).c_r;
    let f_tr = 10.0/0.169;
    // front axle at x=-250 at tau = 5 s; arrival ~ 5 + 250.8/c_r
    let fa = dominant_frequency(&p, 1.7, 4.5, 40.0, 80.0);
    let fr = dominant_frequency(&p, 16.6, 19.4, 40.0, 80.0);
    let fc = dominant_frequency(&p, 10.07-0.5, 10.07+0.5, 40.0, 80.0);
    println!("cpa {fc:.3}");
    for t in [4.0, 7.0, 9.0, 10.07, 11.0, 13.0, 16.0] { let i=(t*2000.0) as usize; let rms=(p.samples[i-500..i+500].iter().map(|x|x*x).sum::<f64>()/1000.0).sqrt(); println!("t {t} rms {rms:.3e}"); }
    println!("approach {fa:.3} expect {:.3}; recede {fr:.3} expect {:.3}; f_tr {f_tr:.3}", f_tr/(1.0-10.0/c_r), f_tr/(1.0+10.0/c_r));

    let t0 = std::time::Instant::now();
    let p60 = pass_by(&sc, &PassBy::new(20.0, -117.0, 117.0).unwrap(), 2000.0).unwrap();
    println!("60 s pass-by: {} samples {:?}", p60.samples.len(), t0.elapsed());
}
#[allow(dead_code)]
fn peaks(p: &Record, a: f64, b: f64) {
    let i0 = (a * p.sample_rate_hz) as usize; let i1 = (b * p.sample_rate_hz) as usize;
    let r = Record { samples: p.samples[i0..i1].to_vec(), start_s: 0.0, ..p.clone() };
    let x = transform(&r);
    let df = p.sample_rate_hz / r.samples.len() as f64;
    let mags: Vec<f64> = x.iter().map(|v| v.norm()).collect();
    let fr: Vec<f64> = (0..mags.len()).map(|k| k as f64 * df).collect();
    for q in seisig::peaks::find_peaks(&fr, &mags, 0.05, 8) { println!("  {:.2} Hz {:.3e}", q.frequency_hz, q.amplitude); }
}
