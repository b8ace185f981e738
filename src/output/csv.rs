//! The spectrum as CSV: one header row, one row per bin 0 … f_max, the
//! magnitudes of every stage, shortest round-trip (full precision) floats.

use serde::Serialize;

use crate::model::pipeline::magnitude;
use crate::model::Spectrum;
use crate::Result;

/// The header, fixed: a user's scripts depend on it.
pub const HEADER: [&str; 5] = [
    "frequency_hz",
    "track_input_m_per_hz",
    "force_axle_n_per_hz",
    "force_vehicle_n_per_hz",
    "velocity_m_s_per_hz",
];

/// One row: frequency and |z_r|, |F_t|, |F_z^mw|, |v_z|.
#[derive(Debug, Serialize)]
pub struct Row {
    /// Hz.
    pub frequency_hz: f64,
    /// |z_r(ω)|, m/Hz.
    pub track_input_m_per_hz: f64,
    /// |F_t(ω)|, N/Hz.
    pub force_axle_n_per_hz: f64,
    /// |F_z^mw(ω)|, N/Hz.
    pub force_vehicle_n_per_hz: f64,
    /// |v_z(ω)|, (m/s)/Hz.
    pub velocity_m_s_per_hz: f64,
}

/// The rows of a spectrum.
pub fn rows(s: &Spectrum) -> impl Iterator<Item = Row> + '_ {
    (0..s.frequency_hz.len()).map(move |k| Row {
        frequency_hz: s.frequency_hz[k],
        track_input_m_per_hz: magnitude(s.track_input[k]),
        force_axle_n_per_hz: magnitude(s.force_axle[k]),
        force_vehicle_n_per_hz: magnitude(s.force_vehicle[k]),
        velocity_m_s_per_hz: magnitude(s.velocity[k]),
    })
}

/// Serialise a spectrum to CSV bytes.
pub fn to_bytes(s: &Spectrum) -> Result<Vec<u8>> {
    s.check_finite()?;
    let mut w = ::csv::Writer::from_writer(Vec::with_capacity(s.frequency_hz.len() * 90));
    for row in rows(s) {
        // Serialising plain f64 fields into a Vec cannot fail.
        w.serialize(row).expect("in-memory CSV of numbers");
    }
    Ok(w.into_inner().expect("in-memory writer flushes"))
}

/// Column names of one vehicle's group when several vehicles share a file:
/// `<stem>_<column>` for every column but `frequency_hz`
/// (e.g. `leopard1_velocity_m_s_per_hz`).
pub fn group_header(stem: &str) -> Vec<String> {
    HEADER[1..].iter().map(|c| format!("{stem}_{c}")).collect()
}

/// Several spectra on one grid as CSV: `frequency_hz`, then one column
/// group per (stem, spectrum) in the order given. Stems must be unique.
pub fn grouped_to_bytes(groups: &[(String, &Spectrum)]) -> Result<Vec<u8>> {
    let Some((_, first)) = groups.first() else {
        return Ok(Vec::new());
    };
    let mut columns = Vec::new();
    for (stem, s) in groups {
        s.check_finite()?;
        assert_eq!(
            s.frequency_hz, first.frequency_hz,
            "spectra of one file share a grid"
        );
        let rows: Vec<Row> = rows(s).collect();
        let names = group_header(stem);
        columns.push((
            names[0].clone(),
            rows.iter().map(|r| r.track_input_m_per_hz).collect(),
        ));
        columns.push((
            names[1].clone(),
            rows.iter().map(|r| r.force_axle_n_per_hz).collect(),
        ));
        columns.push((
            names[2].clone(),
            rows.iter().map(|r| r.force_vehicle_n_per_hz).collect(),
        ));
        columns.push((
            names[3].clone(),
            rows.iter().map(|r| r.velocity_m_s_per_hz).collect(),
        ));
    }
    columns_to_bytes(&first.frequency_hz, &columns)
}

/// `frequency_hz` and named columns of equal length as CSV, floats in the
/// shortest form that parses back to the same bits (as [`to_bytes`]).
pub fn columns_to_bytes(frequency_hz: &[f64], columns: &[(String, Vec<f64>)]) -> Result<Vec<u8>> {
    if let Some((name, _)) = columns
        .iter()
        .find(|(_, c)| c.iter().any(|x| !x.is_finite()))
    {
        return Err(crate::Error::Usage(format!(
            "column {name} is not finite: refusing to write it"
        )));
    }
    let mut w = ::csv::Writer::from_writer(Vec::new());
    let mut header = vec!["frequency_hz".to_string()];
    header.extend(columns.iter().map(|(n, _)| n.clone()));
    // Writing strings into a Vec cannot fail.
    w.write_record(&header).expect("in-memory CSV");
    let mut record = Vec::with_capacity(header.len());
    for (k, f) in frequency_hz.iter().enumerate() {
        record.clear();
        record.push(format!("{f:?}"));
        record.extend(columns.iter().map(|(_, c)| format!("{:?}", c[k])));
        w.write_record(&record).expect("in-memory CSV");
    }
    Ok(w.into_inner().expect("in-memory writer flushes"))
}
