//! `seisig sweep`: one vehicle over a grid of speeds, distances and loss
//! factors; cases in parallel, outputs streamed in case order.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use num_complex::Complex64;
use rayon::prelude::*;

use super::args::{scenario, ModelArgs, Overrides, TransformArg};
use super::Outcome;
use seisig::model::pipeline::FixedStages;
use seisig::model::Scenario;
use seisig::output::heatmap::{self, HeatMap, Overlay};
use seisig::output::{atomic, guard};
use seisig::sweep::{
    self, parse_values, run_cases_with, Case, CaseGrid, Scratch, Shard, PEAKS_HEADER,
    SPECTRA_HEADER,
};
use seisig::{Error, Result};

/// `--spectra`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SpectraArg {
    /// Write spectra.csv.
    Csv,
    /// Skip it (peaks, heat map and JSON only).
    None,
}

/// Options of `seisig sweep`.
#[derive(Debug, Args)]
#[command(after_help = "Examples:
  seisig sweep --vehicle leopard1 --speed 1:15:0.1 --out sweep-leopard
  seisig sweep --vehicle fuchs --speed 2:8:0.5 --range 11.8,30,100 --loss-factor 0.05,0.1 --out fuchs
  seisig sweep --vehicle leopard1 --speed 1:15:0.001 --shard 3/8 --out shard-3 --spectra none")]
pub struct SweepArgs {
    /// Built-in vehicle or path to a vehicle TOML file.
    #[arg(long, value_name = "NAME|PATH")]
    pub vehicle: String,
    /// Speeds, m/s: START:STOP:STEP (STOP included when on the grid), a comma list, or one value.
    #[arg(long, value_name = "LIST", allow_hyphen_values = true)]
    pub speed: String,
    /// Distances ρ, m (same forms).
    #[arg(
        long,
        value_name = "LIST",
        default_value = "11.8",
        allow_hyphen_values = true
    )]
    pub range: String,
    /// Each axle at its own distance: the path passes the sensor this far
    /// away, m; the second axis is then --position (not --range).
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub offset: Option<f64>,
    /// With --offset: positions of the first axle along the path, m (same
    /// forms; 0 at the closest approach, negative approaching) [default: 0].
    #[arg(long, value_name = "LIST", allow_hyphen_values = true)]
    pub position: Option<String>,
    /// Loss factors γ (same forms) [default: the ground file's].
    #[arg(long, value_name = "LIST", allow_hyphen_values = true)]
    pub loss_factor: Option<String>,
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR", default_value = "sweep")]
    pub out: PathBuf,
    /// Strongest velocity peaks per case in peaks.csv (at most 1000).
    #[arg(long, value_name = "N", default_value_t = 5)]
    pub peaks: usize,
    /// Write spectra.csv, or not.
    #[arg(long, value_enum, default_value_t = SpectraArg::Csv)]
    pub spectra: SpectraArg,
    /// Worker threads [default: all cores; at most 4 x the cores, more are capped with a note].
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Compute only the K-th of N interleaved slices of the cases (cases i with i mod N = K-1).
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Refuse sweeps with more cases than this (at most 100000000).
    #[arg(long, value_name = "N", default_value_t = 1_000_000)]
    pub max_cases: usize,
    /// How Eq 2 is evaluated (closed form by default: exact, and faster than the FFT here).
    #[arg(long, value_enum, default_value_t = TransformArg::Exact)]
    pub transform: TransformArg,
    /// Model and grid options.
    #[command(flatten)]
    pub model: ModelArgs,
}

/// Most `--peaks` per case (a case has 2001 bins by default; a longer
/// list is no longer a list of peaks).
pub const MAX_PEAKS: usize = 1000;
/// Most `--max-cases` (the cases are computed from their index, never
/// stored: the limit keeps one run's time finite, shards split the rest).
pub const MAX_CASES_LIMIT: usize = 100_000_000;
/// Most threads per available core for `--jobs`.
pub const JOBS_PER_CORE: usize = 4;

/// The threads `--jobs` asks for, capped at [`JOBS_PER_CORE`] per available
/// core (a note says so); 0 is refused.
pub fn worker_threads(jobs: Option<usize>) -> Result<usize> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let cap = JOBS_PER_CORE * cores;
    match jobs {
        None => Ok(cores),
        Some(0) => Err(Error::invalid(
            "command line",
            "--jobs",
            0,
            "must be at least 1",
        )),
        Some(n) if n > cap => {
            eprintln!(
                "seisig: note: --jobs {n} capped at {cap} ({JOBS_PER_CORE} x the {cores} available cores)"
            );
            Ok(cap)
        }
        Some(n) => Ok(n),
    }
}

/// Refuse a count flag above its limit, before anything is sized by it.
fn at_most(flag: &str, n: usize, limit: usize, why: &str) -> Result<()> {
    if n > limit {
        return Err(Error::invalid(
            "command line",
            flag,
            n,
            format!("must be at most {limit} ({why})"),
        ));
    }
    Ok(())
}

/// Cases computed together before their rows are written.
const BATCH: usize = 256;
/// Most bytes of outcomes one batch may hold (BATCH is lowered to fit).
const BATCH_BYTES: usize = 256 << 20;
/// Most heat-map columns (bins are max-pooled down to it) and rows
/// (speeds are thinned evenly down to it).
const MAP_COLS: usize = 1200;
const MAP_ROWS: usize = 2000;
/// Most heat maps (one per range and loss factor) a sweep draws: each
/// spills up to MAP_ROWS × MAP_COLS levels to disk ([`Spill`]).
pub const MAX_MAPS: usize = 100;
/// Most bytes of speed-independent stages computed ahead of the cases.
const FIXED_BYTES: usize = 1 << 30;
/// Track harmonics n V/a drawn over the heat maps: up to this n, only those
/// the profile has (the half-sine: 1 and the even ones).
const MAP_HARMONICS: u32 = 8;

/// The parsed and checked plan of a sweep.
struct Plan {
    base: Scenario,
    vehicle_source: String,
    ground_source: String,
    ground_name: String,
    speeds: Vec<f64>,
    ranges: Vec<f64>,
    losses: Vec<f64>,
    /// `--loss-factor` given: it replaces every layer's too.
    losses_given: bool,
    shard: Shard,
    /// Worker threads (`--jobs`, capped).
    threads: usize,
    /// The vehicle and ground files read (no output may overwrite them).
    inputs: Vec<PathBuf>,
}

fn plan(args: &SweepArgs) -> Result<Plan> {
    super::args::sample_rate_needs_fft(args.transform, &args.model)?;
    at_most(
        "--peaks",
        args.peaks,
        MAX_PEAKS,
        "the strongest peaks of each case",
    )?;
    at_most(
        "--max-cases",
        args.max_cases,
        MAX_CASES_LIMIT,
        "split larger sweeps with --shard K/N",
    )?;
    let speeds = parse_values("--speed", &args.speed)?;
    // With --offset the second axis is the position along the path (held in
    // the cases' `range_m`, see `sweep::scenario_for`).
    let (ranges, geometry) = match (args.offset, &args.position) {
        (None, None) => (parse_values("--range", &args.range)?, None),
        (None, Some(_)) => {
            return Err(Error::Usage(
                "--position needs --offset (the closest distance of the path to the sensor)".into(),
            ))
        }
        (Some(d), text) => {
            if args.range != "11.8" {
                return Err(Error::Usage(
                    "--range and --offset exclude each other: with --offset each axle's distance follows from --position"
                        .into(),
                ));
            }
            let positions = parse_values("--position", text.as_deref().unwrap_or("0"))?;
            let g = seisig::model::pipeline::Geometry::new(d, positions[0])?;
            (positions, Some(g))
        }
    };
    let o = Overrides {
        range_m: geometry.map_or(ranges[0], |g| g.position_m.hypot(g.offset_m)),
        speed_m_s: Some(speeds[0]),
        loss_factor: None,
        transform: args.transform.into(),
        geometry,
    };
    let (mut base, vsrc, gsrc, ground_name) = scenario(&args.vehicle, o, &args.model)?;
    super::args::without_engine(&mut base, "sweep");
    let losses = match &args.loss_factor {
        Some(text) => parse_values("--loss-factor", text)?,
        None => vec![base.ground().loss_factor()],
    };
    let shard = args
        .shard
        .as_deref()
        .map(Shard::parse)
        .transpose()?
        .unwrap_or(Shard::ALL);
    let total = speeds.len() as f64 * ranges.len() as f64 * losses.len() as f64;
    if total > args.max_cases as f64 {
        return Err(Error::Usage(format!(
            "the sweep has {total} cases, more than --max-cases {}: narrow --speed/--range/--loss-factor, \
             split it with --shard K/N, or raise --max-cases",
            args.max_cases
        )));
    }
    let threads = worker_threads(args.jobs)?;
    let losses_given = args.loss_factor.is_some();
    // Check every case before computing any: one bad speed or loss factor
    // must not stop a long run half-way. What a case's checks depend on
    // splits into its speed (the window against the pulse period, the
    // phases' precision, the FFT's size) and its range and loss factor
    // (their values, the wave field's cost): every combination at the first
    // speed, then every speed at the first combination, covers every case,
    // and the first failure is the one the cases in order would meet first.
    let grid = CaseGrid {
        speeds: &speeds,
        ranges: &ranges,
        loss_factors: &losses,
        every_layer: losses_given,
    };
    let combos = grid.combinations();
    for i in (0..combos).chain((1..speeds.len()).map(|s| s * combos)) {
        let sc = sweep::scenario_for(&base, &grid.case(i))?;
        sc.validate()?;
        super::args::refuse_costly(&sc)?;
    }
    Ok(Plan {
        base,
        vehicle_source: vsrc.origin,
        ground_source: gsrc.origin,
        ground_name,
        speeds,
        ranges,
        losses,
        losses_given,
        shard,
        threads,
        inputs: [vsrc.path, gsrc.path].into_iter().flatten().collect(),
    })
}

impl Plan {
    /// The cases, from their index.
    fn grid(&self) -> CaseGrid<'_> {
        CaseGrid {
            speeds: &self.speeds,
            ranges: &self.ranges,
            loss_factors: &self.losses,
            every_layer: self.losses_given,
        }
    }

    /// Cases this run computes (its shard's).
    fn cases_here(&self) -> usize {
        self.grid().count_in(self.shard)
    }
}

/// Free bytes on the file system holding `dir` (or its nearest existing
/// ancestor); None where the platform cannot say.
fn free_bytes(dir: &Path) -> Option<u64> {
    let mut p = dir.to_path_buf();
    while !p.exists() {
        p = p.parent()?.to_path_buf();
        if p.as_os_str().is_empty() {
            p = PathBuf::from(".");
        }
    }
    fs4::available_space(&p).ok()
}

/// One heat map being filled: its range and loss factor, the speed of each
/// row it keeps with where the row is in the [`Spill`], and the largest
/// finite level of its rows (the colour scale's top).
struct MapRows {
    range_m: f64,
    loss_factor: f64,
    rows: Vec<(f64, u64)>,
    top: f32,
}

/// The heat maps' pooled rows, written as they come (f32, little-endian)
/// to one anonymous temporary file in --out, and read back when the maps
/// are drawn, one map at a time, a row at a time: what the sweep holds in
/// memory does not grow with its speeds (a map is up to MAP_ROWS ×
/// MAP_COLS × 4 bytes = 9.6 MB of the file, 0.96 GB for MAX_MAPS). The file
/// has no name (`O_TMPFILE`, or unlinked as soon as created), so nothing is
/// left behind however the run ends, SIGKILL included; the space is freed
/// when the process closes it.
struct Spill {
    out: std::io::BufWriter<std::fs::File>,
    len: u64,
    /// Levels a row (every row of a sweep has the same bins).
    cols: usize,
    dir: PathBuf,
}

impl Spill {
    fn new(dir: &Path, cols: usize) -> Result<Spill> {
        let file = tempfile::tempfile_in(dir).map_err(|e| spill_error(dir, e))?;
        Ok(Spill {
            out: std::io::BufWriter::with_capacity(1 << 16, file),
            len: 0,
            cols,
            dir: dir.to_path_buf(),
        })
    }

    /// Append a row; where it starts.
    fn push(&mut self, row: &[f32]) -> Result<u64> {
        if row.len() != self.cols {
            return Err(spill_error(
                &self.dir,
                format!("a row of {} levels, not {}", row.len(), self.cols),
            ));
        }
        let at = self.len;
        for x in row {
            self.out
                .write_all(&x.to_le_bytes())
                .map_err(|e| spill_error(&self.dir, e))?;
        }
        self.len += 4 * row.len() as u64;
        Ok(at)
    }

    /// Every row written: the file to read them from.
    fn finish(self) -> Result<SpillFile> {
        let file = self
            .out
            .into_inner()
            .map_err(|e| spill_error(&self.dir, e.into_error()))?;
        Ok(SpillFile {
            file,
            cols: self.cols,
            dir: self.dir,
        })
    }
}

/// A [`Spill`] written, to read rows from.
struct SpillFile {
    file: std::fs::File,
    cols: usize,
    dir: PathBuf,
}

/// One map's rows in a [`SpillFile`], for the renderer.
struct SpilledRows<'a> {
    spill: &'a SpillFile,
    /// Where each row starts, in the map's row order.
    at: Vec<u64>,
    top: f32,
    bytes: Vec<u8>,
    row: Vec<f32>,
}

impl heatmap::LevelRows for SpilledRows<'_> {
    fn top(&self) -> f32 {
        self.top
    }

    fn row(&mut self, i: usize) -> Result<&[f32]> {
        use std::io::{Read, Seek, SeekFrom};
        let (cols, dir) = (self.spill.cols, &self.spill.dir);
        let at = *self
            .at
            .get(i)
            .ok_or_else(|| spill_error(dir, format!("no row {i}")))?;
        self.bytes.resize(4 * cols, 0);
        let mut f = &self.spill.file;
        f.seek(SeekFrom::Start(at))
            .and_then(|_| f.read_exact(&mut self.bytes))
            .map_err(|e| spill_error(dir, e))?;
        self.row.clear();
        self.row.extend(
            self.bytes
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        );
        Ok(&self.row)
    }
}

fn spill_error(dir: &Path, e: impl std::fmt::Display) -> Error {
    Error::write(
        dir,
        format!("the heat maps' rows, in a temporary file there: {e}"),
    )
}

/// Max-pool |v_z| to at most MAP_COLS columns, in dB re 1 (m/s)/Hz.
fn pooled_db(v: &[f64]) -> Vec<f32> {
    let cols = v.len().clamp(1, MAP_COLS);
    // Column c pools the bins from ⌊c n / cols⌋ to the next column's start
    // (at least one bin): the starts by a running quotient and remainder,
    // not two integer divisions a column.
    let (step, extra) = (v.len() / cols, v.len() % cols);
    let (mut start, mut rest) = (0, 0);
    let pooled: Vec<f64> = (0..cols)
        .map(|_| {
            let a = start;
            start += step;
            rest += extra;
            if rest >= cols {
                rest -= cols;
                start += 1;
            }
            let b = start.max(a + 1).min(v.len());
            v[a..b].iter().cloned().fold(0.0, f64::max)
        })
        .collect();
    let mut levels = vec![0.0; cols];
    heatmap::levels_db(&pooled, &mut levels);
    // An underflowed level is no level (drawn at the floor).
    for (level, &m) in levels.iter_mut().zip(&pooled) {
        // (m is a maximum from 0: never NaN.)
        if m < seisig::model::check::UNDERFLOW {
            *level = f32::NEG_INFINITY;
        }
    }
    levels
}

/// Run `seisig sweep`.
pub fn run(args: &SweepArgs) -> Result<Outcome> {
    let p = plan(args)?;
    let bins = p.base.grid.n_bins();
    let keep_spectra = args.spectra == SpectraArg::Csv;
    check_outputs(args, &p, keep_spectra)?;
    let (fields, seconds) = wave_fields(&p, bins)?;
    let what = format!("the sweep's {fields} layered wave field(s) (--green full)");
    let remedy =
        "narrow --range or --loss-factor, lower --fmax, raise --df, or split it with --shard K/N";
    if let Some(note) = seisig::model::layered::guard_seconds(&what, seconds, remedy)? {
        eprintln!("seisig: note: {note}");
    }
    if keep_spectra {
        let need = p.cases_here() as u64 * sweep::estimated_bytes_per_case(bins);
        if let Some(free) = free_bytes(&args.out) {
            if need > free {
                return Err(Error::Usage(format!(
                    "spectra.csv would need about {:.1} GB for {} cases and {} has {:.1} GB free: \
                     use --spectra none, fewer cases, or --shard",
                    need as f64 / 1e9,
                    p.cases_here(),
                    args.out.display(),
                    free as f64 / 1e9
                )));
            }
        }
    }
    std::fs::create_dir_all(&args.out).map_err(|e| Error::Write {
        path: args.out.clone(),
        source: e,
    })?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(p.threads)
        .build()
        .map_err(|e| Error::Usage(format!("--jobs: cannot start the threads: {e}")))?;

    // Registered temporaries: removed if the run is interrupted (SIGINT, SIGTERM).
    let mut registered = Vec::new();
    let mut stage = |name: &str| -> Result<(tempfile::NamedTempFile, PathBuf)> {
        let path = args.out.join(name);
        let (tmp, token) = atomic::temporary_in(&args.out).map_err(|e| Error::Write {
            path: path.clone(),
            source: e,
        })?;
        registered.push(token);
        Ok((tmp, path))
    };
    let mut spectra = if keep_spectra {
        Some((stage("spectra.csv")?, Vec::<u8>::new()))
    } else {
        None
    };
    let (peaks_tmp, peaks_path) = stage("peaks.csv")?;
    let mut peaks_out = std::io::BufWriter::with_capacity(1 << 20, peaks_tmp);
    let werr = |path: &Path, e: std::io::Error| Error::Write {
        path: path.to_path_buf(),
        source: e,
    };
    peaks_out
        .write_all(seisig::sweep::header_for(PEAKS_HEADER, p.base.geometry.is_some()).as_bytes())
        .map_err(|e| werr(&peaks_path, e))?;
    if let Some(((tmp, path), _)) = &mut spectra {
        tmp.write_all(
            seisig::sweep::header_for(SPECTRA_HEADER, p.base.geometry.is_some()).as_bytes(),
        )
        .map_err(|e| werr(path, e))?;
    }

    let here = p.cases_here();
    let bar = if std::io::stderr().is_terminal() {
        let b = indicatif::ProgressBar::new(here as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:40}] {pos}/{len} cases, {eta} left",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    } else {
        indicatif::ProgressBar::hidden()
    };

    let combos = p.ranges.len() * p.losses.len();
    let mut maps: Vec<MapRows> = Vec::new();
    let mut spill: Option<Spill> = None;
    if combos > MAX_MAPS {
        eprintln!(
            "seisig: note: {combos} combinations of --range and --loss-factor: heat maps are drawn for at most \
             {MAX_MAPS}, so none is (peaks.csv and spectra.csv are complete)"
        );
    } else {
        for &range_m in &p.ranges {
            for &loss_factor in &p.losses {
                maps.push(MapRows {
                    range_m,
                    loss_factor,
                    rows: Vec::new(),
                    top: f32::MIN,
                });
            }
        }
        spill = Some(Spill::new(&args.out, bins.clamp(1, MAP_COLS))?);
    }
    let grid = p.grid();
    // Each map's rows: this run's speeds of its combination (every speed,
    // or a shard's arithmetic progression of them), thinned evenly to at
    // most MAP_ROWS: (first speed, stride, keep every thin-th).
    let map_rows: Vec<Option<(usize, usize, usize)>> = (0..maps.len())
        .map(|c| {
            grid.rows_in(p.shard, c)
                .map(|(first, stride, n)| (first, stride, n.div_ceil(MAP_ROWS).max(1)))
        })
        .collect();
    let keeps_row = |c: &Case| -> bool {
        let speed_index = c.index / combos;
        map_rows
            .get(c.index % combos)
            .copied()
            .flatten()
            .is_some_and(|(first, stride, thin)| {
                speed_index >= first && ((speed_index - first) / stride) % thin == 0
            })
    };
    // The speed-independent stages, once per (range, loss factor), in case
    // order (unless too large: precomputed_combos).
    let fixed: Vec<FixedStages> = (0..precomputed_combos(combos, bins))
        .map(|i| sweep::scenario_for(&p.base, &grid.case(i)).map(|sc| sc.fixed_stages()))
        .collect::<Result<_>>()?;
    let mut underflowed = 0usize;
    let mut progress = Progress::new(here, !std::io::stderr().is_terminal());
    let mut indices = grid.indices(p.shard);
    let mut batch: Vec<usize> = Vec::with_capacity(batch_len(bins, keep_spectra));
    // The cases of one combination go LANES to a group (computed together,
    // sweep::run_cases_with), each with its heat-map row if its map keeps
    // it (pooled in the workers: 1200 logarithms a row), the row's top
    // level, whether |v_z| has underflowed and the case's rows of
    // peaks.csv, back in case order after.
    type Done = (
        Result<sweep::Outcome>,
        Option<(Vec<f32>, f32)>,
        bool,
        Vec<u8>,
    );
    let compute = |batch: &[usize]| -> Vec<Option<Done>> {
        let groups = sweep::lane_groups(batch, combos);
        let done: Vec<Vec<(usize, Done)>> = groups
            .par_iter()
            .map_init(Scratch::default, |scratch, group| {
                let cases: Vec<Case> = group.iter().map(|&pos| grid.case(batch[pos])).collect();
                let outcomes = run_cases_with(
                    &p.base,
                    &cases,
                    fixed.get(batch[group[0]] % combos),
                    args.peaks,
                    keep_spectra,
                    scratch,
                );
                group
                    .iter()
                    .zip(cases.iter().zip(outcomes))
                    .map(|(&pos, (c, mut o))| {
                        let row = match &o {
                            Ok(o) if keeps_row(c) => {
                                let row = pooled_db(&o.velocity);
                                let top = heatmap::largest_finite(&row);
                                Some((row, top))
                            }
                            _ => None,
                        };
                        let underflowed = o.as_ref().is_ok_and(|o| o.significant_max.is_none());
                        let mut peak_bytes = Vec::new();
                        if let Ok(o) = &mut o {
                            sweep::peak_rows(o, &mut peak_bytes);
                            // Written from the row, the peaks and (with
                            // spectra) the spectrum: |v_z| goes back to this
                            // thread's next cases.
                            if !keep_spectra {
                                scratch.recycle(std::mem::take(&mut o.velocity));
                            }
                        }
                        (pos, (o, row, underflowed, peak_bytes))
                    })
                    .collect()
            })
            .collect();
        let mut outcomes: Vec<Option<Done>> = (0..batch.len()).map(|_| None).collect();
        for (pos, d) in done.into_iter().flatten() {
            outcomes[pos] = Some(d);
        }
        outcomes
    };
    // One batch's outcomes into the streams and the spill, in case order.
    let mut write = |outcomes: Vec<Option<Done>>| -> Result<()> {
        for (o, row, low, peak_bytes) in outcomes.into_iter().flatten() {
            let o = o?;
            underflowed += usize::from(low);
            peaks_out
                .write_all(&peak_bytes)
                .map_err(|e| werr(&peaks_path, e))?;
            if let Some(((tmp, path), buf)) = &mut spectra {
                buf.clear();
                sweep::spectra_rows(&o, buf);
                tmp.write_all(buf).map_err(|e| werr(path, e))?;
            }
            if let (Some(map), Some((row, top)), Some(spill)) =
                (maps.get_mut(o.case.index % combos), row, &mut spill)
            {
                map.rows.push((o.case.speed_m_s, spill.push(&row)?));
                map.top = map.top.max(top);
            }
        }
        Ok(())
    };
    // Without spectra, a batch is written while the next one is computed
    // (rayon::join: the writing is one task among the workers'), so the
    // workers do not wait for the writing; with spectra one batch at a
    // time (a batch of spectra is tens of MB).
    let mut pending: Option<Vec<Option<Done>>> = None;
    loop {
        batch.clear();
        batch.extend(indices.by_ref().take(batch_len(bins, keep_spectra)));
        let written = pending.as_ref().map_or(0, |o| o.len());
        if batch.is_empty() {
            if let Some(last) = pending.take() {
                write(last)?;
            }
        } else if keep_spectra {
            let done = pool.install(|| compute(&batch));
            write(done)?;
            bar.inc(batch.len() as u64);
            progress.done(batch.len());
            continue;
        } else {
            let previous = pending.take();
            let (done, result) = pool.install(|| {
                rayon::join(|| compute(&batch), || previous.map_or(Ok(()), &mut write))
            });
            result?;
            pending = Some(done);
        }
        if written > 0 {
            bar.inc(written as u64);
            progress.done(written);
        }
        if batch.is_empty() {
            break;
        }
    }
    bar.finish_and_clear();
    if underflowed > 0 {
        eprintln!(
            "seisig: note: in {underflowed} of {} cases |v_z| is 0 or has underflowed (every bin below {:e} (m/s)/Hz): \
             they have no peaks in peaks.csv",
            here,
            seisig::model::check::UNDERFLOW
        );
    }

    // Heat maps and JSON, rendered and staged one at a time (each map's
    // rows read back from the spill) before anything is renamed into place.
    let fmax = p.base.grid.n_bins().saturating_sub(1) as f64 * p.base.grid.df_hz();
    let single = maps.len() == 1;
    let spill = spill.map(Spill::finish).transpose()?;
    let mut staged = Vec::new();
    let mut map_paths = Vec::new();
    // (No spill, no maps.)
    for m in maps.iter_mut().filter(|m| !m.rows.is_empty()) {
        let Some(spill) = &spill else { break };
        // By speed, as pushed (in case order) where speeds repeat.
        m.rows.sort_by(|a, b| a.0.total_cmp(&b.0));
        let name = map_name(single, p.base.geometry.is_some(), m.range_m, m.loss_factor);
        let map = heat_map(&p, m, spill.cols, fmax);
        let mut rows = SpilledRows {
            spill,
            at: m.rows.iter().map(|r| r.1).collect(),
            top: m.top,
            bytes: Vec::new(),
            row: Vec::new(),
        };
        let path = args.out.join(name);
        // In the sweep's pool: its raster is coloured in parallel.
        let png = pool.install(|| heatmap::render_png_from(&map, &mut rows))?;
        staged.push(atomic::stage_file(&path, &png)?);
        map_paths.push(path);
    }
    drop(spill);
    let json = sweep_json(args, &p, &map_paths);
    let json_path = args.out.join("sweep.json");
    staged.push(atomic::stage_file(&json_path, json.as_bytes())?);
    let mut files = map_paths;
    files.push(json_path);

    // Close the streams, then rename everything into place together.
    let peaks_tmp = peaks_out
        .into_inner()
        .map_err(|e| werr(&peaks_path, e.into_error()))?;
    let mut streams = vec![(peaks_tmp, peaks_path)];
    if let Some((staged, _)) = spectra {
        streams.push(staged);
    }
    for (tmp, path) in &streams {
        tmp.as_file().sync_all().map_err(|e| werr(path, e))?;
    }
    atomic::commit(staged)?;
    let mut written: Vec<String> = files.iter().map(|p| p.display().to_string()).collect();
    for (tmp, path) in streams {
        set_readable(tmp.path());
        tmp.persist(&path).map_err(|e| werr(&path, e.error))?;
        written.push(path.display().to_string());
    }
    drop(registered);
    written.sort();
    // Files a sweep writes that this run did not: left by an earlier run
    // into the same --out, and now out of step with peaks.csv and
    // sweep.json. Not deleted (they are the user's), but named.
    let stale: Vec<String> = std::fs::read_dir(&args.out)
        .map(|dir| {
            let mut names: Vec<String> = dir
                .filter_map(|e| e.ok())
                .map(|e| e.path())
                .filter(|path| {
                    let name = path
                        .file_name()
                        .map(|n| n.to_string_lossy().into_owned())
                        .unwrap_or_default();
                    (name == "spectra.csv" || (name.starts_with("sweep") && name.ends_with(".png")))
                        && !written.contains(&path.display().to_string())
                })
                .map(|path| path.display().to_string())
                .collect();
            names.sort();
            names
        })
        .unwrap_or_default();
    if !stale.is_empty() {
        eprintln!(
            "seisig: note: {} in {} {} from an earlier sweep, not this one: {}",
            if stale.len() == 1 {
                "this file"
            } else {
                "these files"
            },
            args.out.display(),
            if stale.len() == 1 { "is" } else { "are" },
            stale.join(", ")
        );
    }
    let text = format!(
        "seisig sweep: {} of {} ({} x {} x {}{}), wrote {}\n",
        count(here, "case", "cases"),
        p.base.vehicle.name(),
        count(p.speeds.len(), "speed", "speeds"),
        match p.base.geometry {
            Some(g) => format!(
                "{} {} m from the path",
                count(p.ranges.len(), "position", "positions"),
                g.offset_m
            ),
            None => count(p.ranges.len(), "range", "ranges"),
        },
        count(p.losses.len(), "loss factor", "loss factors"),
        if p.shard == Shard::ALL {
            String::new()
        } else {
            format!(", shard {}/{}", p.shard.index, p.shard.count)
        },
        written.join(", ")
    );
    super::library::print(&text)
}

/// Seconds between lines of [`Progress`] (and before the first).
const PROGRESS_EVERY_S: u64 = 5;

/// A line of progress on standard error when it is not a terminal (a log
/// file, a batch job, where the bar is hidden): one every
/// [`PROGRESS_EVERY_S`] seconds once the sweep has run that long, so that a
/// short sweep prints none.
struct Progress {
    enabled: bool,
    start: std::time::Instant,
    next_s: u64,
    done: usize,
    total: usize,
}

impl Progress {
    fn new(total: usize, enabled: bool) -> Self {
        Progress {
            enabled,
            start: std::time::Instant::now(),
            next_s: PROGRESS_EVERY_S,
            done: 0,
            total,
        }
    }

    /// `n` more cases done.
    fn done(&mut self, n: usize) {
        self.done += n;
        let elapsed = self.start.elapsed().as_secs_f64();
        if !self.enabled || elapsed < self.next_s as f64 || self.done >= self.total {
            return;
        }
        self.next_s = elapsed as u64 + PROGRESS_EVERY_S;
        let left = elapsed * (self.total - self.done) as f64 / self.done as f64;
        eprintln!(
            "seisig: sweep: {} of {} cases ({:.0}%), {:.0} s, about {:.0} s left",
            self.done,
            self.total,
            100.0 * self.done as f64 / self.total as f64,
            elapsed,
            left
        );
    }
}

/// "1 case", "3 cases".
fn count(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// The layered wave fields a sweep computes and their estimated time, s
/// (one library estimate per field, summed): one field per range and loss
/// factor when the speed-independent stages are computed ahead (all of
/// them, whatever the shard), else one per case.
fn wave_fields(p: &Plan, bins: usize) -> Result<(usize, f64)> {
    if p.base.site.layers().is_empty()
        || p.base.green != seisig::model::pipeline::GreenFunction::Full
    {
        return Ok((0, 0.0));
    }
    let grid = p.grid();
    // One field per combination when computed ahead, else one per case.
    let fields: Box<dyn Iterator<Item = usize>> =
        if precomputed_combos(grid.combinations(), bins) == grid.combinations() {
            Box::new(0..grid.combinations())
        } else {
            Box::new(grid.indices(p.shard))
        };
    let (mut n, mut seconds) = (0, 0.0);
    for i in fields {
        seconds += sweep::scenario_for(&p.base, &grid.case(i))?.wave_field_seconds();
        n += 1;
    }
    Ok((n, seconds))
}

/// Cases per batch: a batch's outcomes are held together, so fewer cases
/// when each is large (10^7 bins with spectra is 0.8 GB a case).
fn batch_len(bins: usize, keep_spectra: bool) -> usize {
    let per_bin = if keep_spectra {
        4 * std::mem::size_of::<Complex64>() + 2 * std::mem::size_of::<f64>()
    } else {
        std::mem::size_of::<f64>()
    };
    (BATCH_BYTES / bins.saturating_mul(per_bin).max(1)).clamp(1, BATCH)
}

/// How many (range, loss factor) combinations get their speed-independent
/// stages computed ahead: all, or none when they would take more than
/// FIXED_BYTES (each case then computes its own: same numbers, more time).
fn precomputed_combos(combos: usize, bins: usize) -> usize {
    let bytes = combos
        .saturating_mul(bins)
        .saturating_mul(2 * std::mem::size_of::<Complex64>());
    if bytes <= FIXED_BYTES {
        combos
    } else {
        0
    }
}

/// The file name of the heat map of one range and loss factor.
fn map_name(single: bool, placed: bool, range_m: f64, loss_factor: f64) -> String {
    match (single, placed) {
        (true, _) => "sweep.png".to_string(),
        // With --offset the second value is the position along the path.
        (false, true) => format!("sweep_x{range_m}m_g{loss_factor}.png"),
        (false, false) => format!("sweep_r{range_m}m_g{loss_factor}.png"),
    }
}

/// Every file the sweep writes into `--out`, checked against its inputs
/// and each other (a repeated --range value would give two heat maps one
/// name) before any work.
fn check_outputs(args: &SweepArgs, p: &Plan, keep_spectra: bool) -> Result<()> {
    let mut names = vec!["peaks.csv".to_string(), "sweep.json".to_string()];
    if keep_spectra {
        names.push("spectra.csv".into());
    }
    let combos = p.ranges.len() * p.losses.len();
    if combos <= MAX_MAPS {
        for &r in &p.ranges {
            for &g in &p.losses {
                names.push(map_name(combos == 1, p.base.geometry.is_some(), r, g));
            }
        }
    }
    let paths: Vec<PathBuf> = names.iter().map(|n| args.out.join(n)).collect();
    let outputs: Vec<guard::Output> = std::iter::once(guard::Output::new("--out", &args.out))
        .chain(paths.iter().map(|path| guard::Output::new("--out", path)))
        .collect();
    let inputs: Vec<&Path> = p.inputs.iter().map(PathBuf::as_path).collect();
    guard::check(&inputs, &outputs)
}

#[cfg(unix)]
fn set_readable(path: &Path) {
    use std::os::unix::fs::PermissionsExt;
    // Best effort: a private temporary becomes rw-r--r-- like any output.
    let _ = std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o644));
}

#[cfg(not(unix))]
fn set_readable(_path: &Path) {}

fn heat_map(p: &Plan, m: &MapRows, cols: usize, fmax: f64) -> HeatMap {
    let a = p.base.vehicle.profile().pitch_m();
    let (vlo, vhi) = (m.rows[0].0, m.rows[m.rows.len() - 1].0);
    let odd = seisig::peaks::has_odd_lines(p.base.vehicle.profile().shape());
    let overlays = (1..=MAP_HARMONICS)
        .filter(|n| *n == 1 || n % 2 == 0 || odd)
        .map(|n| Overlay {
            label: if n == 1 {
                "V/a".into()
            } else {
                format!("{n} V/a")
            },
            points: (0..=50)
                .map(|i| {
                    let v = vlo + (vhi - vlo) * i as f64 / 50.0;
                    (n as f64 * v / a, v)
                })
                .collect(),
        })
        .filter(|o| o.points.first().is_some_and(|&(f, _)| f < fmax))
        .collect();
    HeatMap {
        title: format!(
            "Ground vibration velocity against speed: {}",
            p.base.vehicle.name()
        ),
        subtitle: format!(
            "{}   {}   γ = {}   T = {} s   {} speed{}",
            p.ground_name,
            match p.base.geometry {
                Some(g) => format!(
                    "path {} m away, first axle at x = {} m",
                    g.offset_m, m.range_m
                ),
                None => format!("ρ = {} m", m.range_m),
            },
            m.loss_factor,
            p.base.grid.window_s(),
            m.rows.len(),
            if m.rows.len() == 1 { "" } else { "s" }
        ),
        frequency_hz: (0..cols)
            .map(|c| fmax * c as f64 / (cols.max(2) - 1) as f64)
            .collect(),
        speeds: m.rows.iter().map(|r| r.0).collect(),
        // Read row by row from the spill (render_png_from).
        level_db: Vec::new(),
        level_label: "|v_z| (dB re 1 (m/s)/Hz)".into(),
        overlays,
        size: (1200, 800),
        x_label: "Frequency f (Hz)".into(),
        y_label: "Vehicle speed V (m/s)".into(),
        scale: seisig::output::heatmap::Scale::Decibels,
        log_y: false,
    }
}

fn sweep_json(args: &SweepArgs, p: &Plan, maps: &[PathBuf]) -> String {
    let placed = p.base.geometry.is_some();
    seisig::output::summary::SweepReport {
        seisig_version: env!("CARGO_PKG_VERSION"),
        command_line: std::env::args().collect(),
        vehicle: p.base.vehicle.name().to_string(),
        vehicle_source: p.vehicle_source.clone(),
        ground: p.ground_name.clone(),
        ground_source: p.ground_source.clone(),
        speeds_m_s: p.speeds.clone(),
        ranges_m: (!placed).then(|| p.ranges.clone()),
        offset_m: p.base.geometry.map(|g| g.offset_m),
        positions_m: placed.then(|| p.ranges.clone()),
        loss_factors: p.losses.clone(),
        case_order: "speed-major: for each speed, each range, each loss factor",
        cases_in_sweep: p.speeds.len() * p.ranges.len() * p.losses.len(),
        cases_in_this_run: p.cases_here(),
        shard: p.shard,
        grid: p.base.grid,
        rayleigh: p.base.rayleigh,
        transform: p.base.transform,
        green: p.base.green,
        layers: p
            .base
            .site
            .layers()
            .iter()
            .map(|l| seisig::output::summary::SweepLayer {
                thickness_m: l.thickness_m,
                shear_speed_m_s: l.material.shear_speed(),
                density_kg_m3: l.material.density_kg_m3(),
                poisson_ratio: l.material.poisson_ratio(),
                loss_factor: l.material.loss_factor(),
            })
            .collect(),
        peaks_per_case: args.peaks,
        spectra: match args.spectra {
            SpectraArg::Csv => "csv",
            SpectraArg::None => "none",
        },
        heat_maps: maps
            .iter()
            .map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
            .collect(),
    }
    .to_json()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What a sweep holds in memory is bounded whatever the grid: the
    /// default keeps its 256-case batches and its precomputed stages; 10^7
    /// bins get small batches and per-case stages.
    #[test]
    fn memory_held_by_a_sweep_is_bounded() {
        assert_eq!(batch_len(2001, true), BATCH);
        assert_eq!(batch_len(2001, false), BATCH);
        assert_eq!(batch_len(10_000_000, true), 1);
        assert!(batch_len(10_000_000, false) * 10_000_000 * 8 <= BATCH_BYTES);
        assert_eq!(batch_len(usize::MAX, true), 1);
        assert_eq!(precomputed_combos(100, 2001), 100);
        assert_eq!(precomputed_combos(1_000_000, 2001), 0);
        assert_eq!(precomputed_combos(usize::MAX, usize::MAX), 0);
    }

    /// The pooled levels are those of the former code, bit for bit: columns
    /// by two divisions each, libm's logarithm (the oracle), on rows of
    /// random levels over 60 decades with zeros and underflowed bins.
    #[test]
    fn pooled_levels_are_the_divisions_and_libm_s() {
        let oracle = |v: &[f64]| -> Vec<f32> {
            let cols = v.len().clamp(1, MAP_COLS);
            (0..cols)
                .map(|c| {
                    let (a, b) = (
                        c * v.len() / cols,
                        ((c + 1) * v.len() / cols).max(c * v.len() / cols + 1),
                    );
                    let m = v[a..b.min(v.len())].iter().cloned().fold(0.0, f64::max);
                    if m >= seisig::model::check::UNDERFLOW {
                        (20.0 * m.log10()) as f32
                    } else {
                        f32::NEG_INFINITY
                    }
                })
                .collect()
        };
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut rand = || rng.gen::<f64>();
        for n in [0, 1, 2, 5, 7, 1199, 1200, 1201, 2001, 2400, 4001, 10_007] {
            let v: Vec<f64> = (0..n)
                .map(|i| match i % 97 {
                    0 => 0.0,
                    1 => 1e-305,
                    _ => 10f64.powf(-50.0 + 60.0 * rand()),
                })
                .collect();
            let (got, want) = (pooled_db(&v), oracle(&v));
            assert_eq!(got.len(), want.len());
            assert!(
                got.iter()
                    .zip(&want)
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "{n} bins"
            );
        }
    }

    fn sweep_args(line: &str, out: &Path) -> SweepArgs {
        use clap::Parser;
        let words = ["seisig", "sweep"]
            .into_iter()
            .map(String::from)
            .chain(line.split_whitespace().map(String::from))
            .chain(["--out".to_string(), out.display().to_string()]);
        match super::super::Cli::try_parse_from(words).unwrap().command {
            super::super::Command::Sweep(a) => a,
            _ => unreachable!(),
        }
    }

    /// The heat maps of a sweep drawn the way they were before the spill:
    /// every kept row of a map pooled into memory (the rows the map keeps
    /// found from their rule: the shard's speeds of its combination, every
    /// ⌈n / MAP_ROWS⌉-th), sorted by speed, rendered from one HeatMap
    /// holding all its levels. (File name, PNG bytes.)
    fn maps_in_memory(args: &SweepArgs) -> Vec<(String, Vec<u8>)> {
        let p = plan(args).unwrap();
        let grid = p.grid();
        let combos = grid.combinations();
        let fmax = p.base.grid.n_bins().saturating_sub(1) as f64 * p.base.grid.df_hz();
        let mut maps = Vec::new();
        for combo in 0..combos {
            let Some((first, stride, n)) = grid.rows_in(p.shard, combo) else {
                continue;
            };
            let thin = n.div_ceil(MAP_ROWS);
            let first_case = grid.case(combo);
            let fixed = sweep::scenario_for(&p.base, &first_case)
                .unwrap()
                .fixed_stages();
            let mut scratch = Scratch::default();
            let mut rows: Vec<(f64, Vec<f32>)> = (0..n)
                .step_by(thin)
                .map(|j| {
                    let c = grid.case((first + j * stride) * combos + combo);
                    let o = sweep::run_case_with(
                        &p.base,
                        &c,
                        Some(&fixed),
                        args.peaks,
                        false,
                        &mut scratch,
                    )
                    .unwrap();
                    (c.speed_m_s, pooled_db(&o.velocity))
                })
                .collect();
            rows.sort_by(|a, b| a.0.total_cmp(&b.0));
            let m = MapRows {
                range_m: first_case.range_m,
                loss_factor: first_case.loss_factor,
                rows: rows.iter().map(|r| (r.0, 0)).collect(),
                top: f32::MIN,
            };
            let mut map = heat_map(&p, &m, rows[0].1.len(), fmax);
            map.level_db = rows.iter().flat_map(|r| r.1.iter().copied()).collect();
            let name = map_name(
                combos == 1,
                p.base.geometry.is_some(),
                m.range_m,
                m.loss_factor,
            );
            maps.push((name, heatmap::render_png(&map).unwrap()));
        }
        maps
    }

    /// A sweep's heat maps, their rows spilled to a temporary file and read
    /// back a row at a time, are byte for byte the maps drawn from all their
    /// rows in memory: six maps whose rows interleave in the spill, a shard
    /// whose maps hold different speeds, repeated and unsorted speeds, and
    /// one map of 2801 speeds thinned to 1401 rows (more rows than the plot
    /// area's pixel rows). Nothing but the outputs is left in --out.
    #[test]
    fn spilled_heat_maps_are_the_in_memory_maps() {
        let dir = tempfile::tempdir().unwrap();
        for (k, line) in [
            "--vehicle fuchs --speed 2:8:0.25 --range 11.8,30,100 --loss-factor 0.05,0.1 --spectra none",
            "--vehicle leopard1 --speed 1:15:0.1 --range 11.8,30,50 --shard 2/4 --spectra none",
            "--vehicle leopard1 --speed 7,5,5,3,9 --range 20,40 --fmax 50 --spectra none",
            "--vehicle leopard1 --speed 1:15:0.005 --fmax 20 --spectra none",
        ]
        .iter()
        .enumerate()
        {
            let out = dir.path().join(format!("s{k}"));
            let args = sweep_args(line, &out);
            run(&args).unwrap();
            let expected = maps_in_memory(&args);
            assert!(!expected.is_empty(), "{line}");
            for (name, png) in &expected {
                let written = std::fs::read(out.join(name)).unwrap();
                assert!(written == *png, "{line}: {name} differs");
            }
            let mut names: Vec<String> = std::fs::read_dir(&out)
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect();
            names.sort();
            let mut outputs: Vec<String> = expected.into_iter().map(|(n, _)| n).collect();
            outputs.extend(["peaks.csv".into(), "sweep.json".into()]);
            outputs.sort();
            assert_eq!(names, outputs, "{line}");
        }
    }

    /// The spill never has a name in its directory (while written, while
    /// read, after it is dropped, and when a run stops half-way with an
    /// error), gives back every row bit for bit, and refuses a row of the
    /// wrong length or a row it does not hold with an error, not a panic.
    #[test]
    fn the_spill_leaves_nothing_behind_and_gives_back_its_rows() {
        use heatmap::LevelRows;
        let dir = tempfile::tempdir().unwrap();
        let listing = || std::fs::read_dir(dir.path()).unwrap().count();
        let rows: Vec<Vec<f32>> = (0..300)
            .map(|i| {
                (0..1200)
                    .map(|j| match (i + j) % 97 {
                        0 => f32::NEG_INFINITY,
                        k => -(i as f32) - k as f32 / 7.0,
                    })
                    .collect()
            })
            .collect();
        let mut spill = Spill::new(dir.path(), 1200).unwrap();
        let at: Vec<u64> = rows.iter().map(|r| spill.push(r).unwrap()).collect();
        assert_eq!(listing(), 0);
        let e = spill.push(&[0.0; 3]).unwrap_err().to_string();
        assert!(e.contains("a row of 3 levels, not 1200"), "{e}");
        let file = spill.finish().unwrap();
        // In reverse, as the raster reads them (top down).
        let mut back = SpilledRows {
            spill: &file,
            at: at.clone(),
            top: f32::MIN,
            bytes: Vec::new(),
            row: Vec::new(),
        };
        for i in (0..rows.len()).rev() {
            let got: Vec<u32> = back.row(i).unwrap().iter().map(|x| x.to_bits()).collect();
            let want: Vec<u32> = rows[i].iter().map(|x| x.to_bits()).collect();
            assert_eq!(got, want, "row {i}");
        }
        let e = back.row(rows.len()).unwrap_err().to_string();
        assert!(e.contains("no row 300"), "{e}");
        assert_eq!(listing(), 0);
        drop(back);
        drop(file);
        assert_eq!(listing(), 0);
        // A run that fails after spilling rows (a write error, a case's
        // error) drops the spill on its way out.
        let fails = || -> Result<()> {
            let mut spill = Spill::new(dir.path(), 2)?;
            spill.push(&[1.0, 2.0])?;
            spill.push(&[1.0])?;
            Ok(())
        };
        assert!(fails().is_err());
        assert_eq!(listing(), 0);
    }
}
