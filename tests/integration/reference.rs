//! Reference values, each with its source, in one place (their
//! tolerances are in [`crate::tolerances`], re-exported here).

use seisig::model::{Scenario, Spectrum};
use seisig::peaks::{principal_peaks, Explainers, Peak};

pub use crate::tolerances::*;

/// Paper, Section 2.2: f_tr = V/a = 23.1 Hz for Leopard 1 at 3.9 m/s.
pub const LEOPARD_TRACK_HZ: f64 = 23.1;
/// Paper, Section 2.2: f_wb = V/E12 = 5.9 Hz.
pub const LEOPARD_WHEELBASE_HZ: f64 = 5.9;
/// Paper, Section 2.2 and Fig 5/7: the Fuchs tread peak at 156 Hz.
pub const FUCHS_TREAD_HZ: f64 = 156.0;
/// Paper, Section 3.2: the distance of Figs 6-9, m.
pub const PAPER_RANGE_M: f64 = 11.8;

/// The paper's case for a built-in vehicle on sand (Table 1, Table 2,
/// T = 0.5 s, Δf = 0.1 Hz, 0-200 Hz, c_R = 0.92 c_t): the library's own
/// definition, which the figures use.
pub fn paper_case(vehicle: &str) -> Scenario {
    seisig::figures::paper_scenario(vehicle).unwrap().0
}

/// The binary, run in `dir`.
pub fn seisig(dir: &std::path::Path) -> assert_cmd::Command {
    let mut c = assert_cmd::Command::cargo_bin("seisig").unwrap();
    c.current_dir(dir);
    c
}

/// Run the binary in `dir` with `args`, asserting success; its stdout.
pub fn run_ok(dir: &std::path::Path, args: &[&str]) -> String {
    let out = seisig(dir).args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// Magnitudes of a column.
pub fn mag(col: &[num_complex::Complex64]) -> Vec<f64> {
    Spectrum::magnitudes(col)
}

/// The reported (non-side-lobe) peaks of a magnitude column.
pub fn peaks_of(
    sc: &Scenario,
    s: &Spectrum,
    col: &[num_complex::Complex64],
    n: usize,
) -> Vec<Peak> {
    let ex = Explainers::for_vehicle(
        &sc.vehicle,
        sc.grid.window_s(),
        sc.grid.df_hz(),
        sc.grid.fmax_hz(),
    );
    principal_peaks(&s.frequency_hz, &mag(col), &ex, n)
}

/// Index and value of the largest element.
pub fn argmax(y: &[f64]) -> (usize, f64) {
    y.iter()
        .cloned()
        .enumerate()
        .fold((0, f64::MIN), |a, (i, v)| if v > a.1 { (i, v) } else { a })
}

/// A run of the binary stopped at a known point by its test hook
/// (`SEISIG_TEST_HOLD`, src/output/atomic.rs): every temporary of its
/// first transaction is complete and none is renamed yet.
pub struct Held {
    pub child: std::process::Child,
    _flag_dir: tempfile::TempDir,
}

impl Held {
    /// Spawn `seisig ARGS` in `dir` and return once it holds (no sleep
    /// race: it is there when the flag file it creates exists). Panics if
    /// the run ends, or has not got there in two minutes.
    pub fn spawn(dir: &std::path::Path, args: &[&str]) -> Held {
        let flag_dir = tempfile::tempdir().unwrap();
        let flag = flag_dir.path().join("held");
        let mut command = std::process::Command::new(env!("CARGO_BIN_EXE_seisig"));
        // The run starts with the default dispositions of the signals the
        // tests send: a test binary started as a background job of a
        // non-interactive shell inherits SIGINT ignored, which seisig
        // rightly keeps ignored (`output::cleanup::install`), and the
        // SIGINT case would wait for ever.
        // SAFETY: `signal` is async-signal-safe, as between fork and exec.
        unsafe {
            use std::os::unix::process::CommandExt;
            command.pre_exec(|| {
                for sig in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
                    libc::signal(sig, libc::SIG_DFL);
                }
                Ok(())
            });
        }
        let mut child = command
            .current_dir(dir)
            .args(args)
            .env("SEISIG_TEST_HOLD", &flag)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let started = std::time::Instant::now();
        while !flag.exists() {
            if let Some(status) = child.try_wait().unwrap() {
                panic!("{args:?} ended ({status}) before its renames");
            }
            assert!(
                started.elapsed() < std::time::Duration::from_secs(120),
                "{args:?} never reached its renames"
            );
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        Held {
            child,
            _flag_dir: flag_dir,
        }
    }

    /// Send `signal` and wait for the run to end.
    pub fn signal(self, signal: libc::c_int) -> std::process::Output {
        // SAFETY: signalling our own child, which has not been waited for.
        unsafe { libc::kill(self.child.id() as libc::pid_t, signal) };
        self.child.wait_with_output().unwrap()
    }
}

/// A CSV of numbers written by seisig: its header and its rows.
pub fn csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}
