//! `seisig spectrum --explain`: the paper's spectrum and each added
//! mechanism's contribution on one chart, as velocity PSDs in dB
//! ([`seisig::model::explain`] states the scale), with a CSV of the same
//! curves and the dominant mechanism of each band in the summary.
//!
//! The list of contributions is built in [`contributions`]: a new
//! mechanism is one more `add_lines` (a deterministic spectrum) or
//! `add_psd` (a random one) there.

use super::files::{csv_png_outputs, default_stem, input_paths, unique_stems};
use super::spectrum::{
    destinations, engine_label, engine_spectrum, report, Computed, SpectrumArgs,
};
use super::Outcome;
use seisig::model::explain::{octave_edges, Explanation};
use seisig::model::pipeline::GreenFunction;
use seisig::model::{Roughness, Scenario, Spectrum};
use seisig::output::atomic::{self, Destination};
use seisig::output::spectrum_plot::{explain_figure, subtitle, Case};
use seisig::output::{csv, guard, plot, summary};
use seisig::Result;

/// The contributions of `sc` (with `roughness`, if any): the track lines
/// by Eq 11 on the half space (the paper's model; in the total unless the
/// scenario uses the full wave field, which then takes its place), the
/// terrain roughness's expected PSD, the engine's lines. Returns the list
/// and the spectrum that counts in the total (for the summary).
pub fn contributions(
    sc: &Scenario,
    ground_name: &str,
    roughness: Option<&Roughness>,
) -> Result<(Explanation, Spectrum)> {
    let full = sc.green == GreenFunction::Full;
    let mut ray_sc = sc.clone();
    ray_sc.green = GreenFunction::Rayleigh;
    ray_sc.site = seisig::Site::half_space(*sc.ground());
    let ray = ray_sc.compute()?;
    let mut e = Explanation::new(ray.frequency_hz.clone(), sc.grid.window_s());
    e.add_lines(
        "track lines, Eq 11 (paper's model)",
        "track_eq11",
        !full,
        &ray.velocity,
    );
    let counted = if full {
        let s = sc.compute()?;
        e.add_lines(
            &format!("track lines, full wave field of {ground_name}"),
            "track_full",
            true,
            &s.velocity,
        );
        s
    } else {
        ray
    };
    if let Some(r) = roughness {
        e.add_psd(
            &format!("terrain roughness, expected PSD: {}", r.label()),
            "roughness",
            true,
            r.velocity_psd(sc),
        );
    }
    if let Some(v) = engine_spectrum(sc) {
        e.add_lines(&engine_label(sc), "engine", true, &v);
    }
    Ok((e, counted))
}

/// Run `seisig spectrum --explain`.
pub fn run(args: &SpectrumArgs) -> Result<Outcome> {
    let (mut sc, vsrc, gsrc, ground_name) =
        super::spectrum::single_scenario(args, "--explain", args.transform.into())?;
    let roughness = super::args::roughness(&args.roughness, &args.model.ground, &mut sc)?;
    let stem = default_stem(&unique_stems(&[&vsrc]), &gsrc, sc.range_m) + "_explain";
    let (csv_dest, png_dest) = destinations(args, &stem);
    guard::check(
        &input_paths(&[&vsrc, &gsrc]),
        &csv_png_outputs(csv_dest.as_ref(), None, png_dest.as_deref()),
    )?;
    let (e, counted) = contributions(&sc, &ground_name, roughness.as_ref())?;
    for note in &counted.notes {
        eprintln!("seisig: {}: {}", sc.vehicle.name(), super::note_text(note));
    }
    let mut columns: Vec<(String, Vec<f64>)> = e
        .contributions
        .iter()
        .map(|c| (format!("{}_psd_m2_s2_per_hz", c.name), c.psd.clone()))
        .collect();
    columns.push(("total_psd_m2_s2_per_hz".into(), e.total()));
    let csv_bytes = csv::columns_to_bytes(&e.frequency_hz, &columns)?;
    let mut files = Vec::new();
    if let Some(Destination::File(p)) = &csv_dest {
        files.push((p.clone(), csv_bytes.clone()));
    }
    if let Some(p) = &png_dest {
        let case = Case {
            scenario: &sc,
            spectrum: &counted,
        };
        let fig = explain_figure(
            &e,
            &format!("Which mechanism dominates where: {}", sc.vehicle.name()),
            &format!(
                "{}   lines as 2|V|²/T",
                subtitle(&[case], &ground_name, true)
            ),
            sc.grid.fmax_hz(),
            args.log_freq,
        );
        files.push((p.clone(), plot::render_for(p, &fig)?));
    }
    atomic::write_all(&files)?;
    let mut outputs = Vec::new();
    if csv_dest == Some(Destination::Stdout) {
        outputs.push("-".to_string());
    }
    outputs.extend(files.iter().map(|(p, _)| p.display().to_string()));
    // The roughness's PSD as computed for the chart (on layered ground
    // with --green full it costs a wave field).
    let rough = roughness.map(|r| {
        let psd = e
            .contributions
            .iter()
            .find(|c| c.name == "roughness")
            .map(|c| c.psd.clone())
            .unwrap_or_default();
        (r, psd)
    });
    let engine = engine_spectrum(&sc);
    let computed = Computed {
        scenario: sc,
        source: vsrc,
        spectrum: counted,
        roughness: rough,
        engine,
    };
    let mut r = report(&computed, &gsrc, &ground_name, outputs);
    r.explain = e.dominance(&octave_edges(computed.scenario.grid.fmax_hz()));
    let text = if args.json {
        summary::json(&r)
    } else {
        summary::human(&r)
    };
    let to_stdout = csv_dest == Some(Destination::Stdout);
    super::finish(&text, to_stdout.then_some(csv_bytes.as_slice()))
}
