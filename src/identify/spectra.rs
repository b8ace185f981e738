//! Short-time spectra of a record for the identifier: Hann-tapered frames,
//! zero-padded, their power |X_k|² and a robust noise floor across
//! frequency, and the peak of a frame in a band refined by a parabola
//! through the log power of the three bins at the maximum (Quinn 1994's
//! estimator family; for a Hann taper with 4× zero padding the bias is
//! below 0.01 bin).

use crate::model::fft;
use crate::signal::Taper;

/// The power spectra of frames of one length.
pub struct Frames {
    /// Frame length, samples.
    pub len: usize,
    /// FFT length (zero padded), samples.
    pub nfft: usize,
    /// Bin spacing, Hz.
    pub df: f64,
    /// Centre time of each frame, s.
    pub times: Vec<f64>,
    /// |X_k|² of each frame (Hann taper), k = 0 … nfft/2.
    pub power: Vec<Vec<f64>>,
}

/// A spectral peak.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// Power at the peak (|X|², the frame's scale).
    pub power: f64,
    /// Power over the noise floor there.
    pub snr: f64,
}

/// The Hann-tapered power spectra of frames of `len` samples every `hop`
/// samples, zero padded to `pad` × `len` (rounded up to a power of two).
pub fn frames(x: &[f64], fs: f64, start_s: f64, len: usize, hop: usize, pad: usize) -> Frames {
    let nfft = (len * pad.max(1)).next_power_of_two();
    let w = Taper::Hann.window(len);
    let plan = fft::forward(nfft);
    let mut buf = plan.make_input_vec();
    let mut spec = plan.make_output_vec();
    let mut times = Vec::new();
    let mut power = Vec::new();
    let mut start = 0;
    while start + len <= x.len() {
        let seg = &x[start..start + len];
        let mean = seg.iter().sum::<f64>() / len as f64;
        buf.iter_mut().for_each(|b| *b = 0.0);
        for ((b, v), wj) in buf.iter_mut().zip(seg).zip(&w) {
            *b = (v - mean) * wj;
        }
        // Buffers come from the plan: the lengths match.
        plan.process(&mut buf, &mut spec)
            .expect("plan-sized buffers");
        power.push(spec.iter().map(|c| c.norm_sqr()).collect());
        times.push(start_s + (start as f64 + 0.5 * (len - 1) as f64) / fs);
        start += hop.max(1);
    }
    Frames {
        len,
        nfft,
        df: fs / nfft as f64,
        times,
        power,
    }
}

/// Bins per block of the noise floor, per unit of zero padding: a line's
/// Hann main lobe spans 4 bins of the unpadded spectrum, so a block of 32
/// holds mostly noise.
const FLOOR_BLOCK: usize = 32;

/// The noise floor of a power spectrum: the median of each block of
/// `FLOOR_BLOCK` × `pad` bins divided by ln 2 (the median of an
/// exponential variable of mean 1 is ln 2), linearly interpolated between
/// block centres. Robust to the few bins a line occupies.
pub fn floor(p: &[f64], pad: usize) -> Vec<f64> {
    let block = FLOOR_BLOCK * pad.max(1);
    let medians: Vec<(f64, f64)> = p
        .chunks(block)
        .enumerate()
        .map(|(b, c)| {
            let mut v = c.to_vec();
            v.sort_by(f64::total_cmp);
            let centre = (b * block) as f64 + 0.5 * (c.len() - 1) as f64;
            (centre, v[v.len() / 2] / std::f64::consts::LN_2)
        })
        .collect();
    (0..p.len())
        .map(|k| {
            let x = k as f64;
            let j = medians.partition_point(|m| m.0 <= x);
            let value = if j == 0 {
                medians[0].1
            } else if j == medians.len() {
                medians[j - 1].1
            } else {
                let (a, b) = (medians[j - 1], medians[j]);
                a.1 + (b.1 - a.1) * (x - a.0) / (b.0 - a.0)
            };
            value.max(f64::MIN_POSITIVE)
        })
        .collect()
}

/// The dynamic range of a record, dB: the comb's whitening floors, and
/// those against which the strongest line is picked, are put no lower
/// than this under the strongest bin of the record's frames. A recorder's
/// own range is 100-140 dB (a 24-bit converter) and a field record's
/// noise is far above it; a noise-free synthetic record's floor is its
/// DFT rounding and the leakage of the drive's fades, 85-300 dB under its
/// line, against which the comb (step 2) read that leakage at f_tr/2 as
/// a line and took the sub-harmonic (noise-free campaign geometries,
/// 2026-12-24: f_tr right in 83 of 100 light tracked, 75 of 100 Leopard
/// and 30 of 40 truck records; 100, 98 and 40 with this floor). A record
/// with noise keeps its floors: the campaign at 10 dB in band
/// gave the same counts in every cell.
pub const DYNAMIC_RANGE_DB: f64 = 70.0;

/// The least floor of a record's frames `power`: [`DYNAMIC_RANGE_DB`]
/// under their largest bin.
pub fn least_floor(power: &[Vec<f64>]) -> f64 {
    let top = power.iter().flatten().copied().fold(0.0, f64::max);
    top * 10f64.powf(-DYNAMIC_RANGE_DB / 10.0)
}

/// Raises every floor of `floors` (one per frame of `power`) to
/// [`least_floor`].
pub fn limit_dynamic_range(floors: &mut [Vec<f64>], power: &[Vec<f64>]) {
    let least = least_floor(power);
    floors.iter_mut().flatten().for_each(|x| *x = x.max(least));
}

/// The noise floor at bin `k` from the bins within ±`half` of it alone:
/// their median divided by ln 2 (as [`floor`], for one place).
pub fn local_floor(p: &[f64], k: usize, half: usize) -> f64 {
    let (a, b) = (k.saturating_sub(half), (k + half + 1).min(p.len()));
    let mut v = p[a..b].to_vec();
    let mid = v.len() / 2;
    let (_, m, _) = v.select_nth_unstable_by(mid, f64::total_cmp);
    (*m / std::f64::consts::LN_2).max(f64::MIN_POSITIVE)
}

/// The largest bin of `p` in [lo, hi] Hz (bins of `df`), refined by a
/// parabola through the log power of its neighbours; `floor(k)` gives the
/// SNR. None when the band holds no interior bin.
pub fn peak(p: &[f64], floor: &dyn Fn(usize) -> f64, df: f64, lo: f64, hi: f64) -> Option<Peak> {
    let k0 = ((lo / df).ceil().max(1.0)) as usize;
    let k1 = ((hi / df).floor() as usize).min(p.len().saturating_sub(2));
    if k1 < k0 {
        return None;
    }
    let k = (k0..=k1).max_by(|&i, &j| p[i].total_cmp(&p[j]))?;
    let (l, c, r) = (
        p[k - 1].max(f64::MIN_POSITIVE).ln(),
        p[k].max(f64::MIN_POSITIVE).ln(),
        p[k + 1].max(f64::MIN_POSITIVE).ln(),
    );
    let den = l - 2.0 * c + r;
    let shift = if den < 0.0 {
        (0.5 * (l - r) / den).clamp(-0.5, 0.5)
    } else {
        0.0
    };
    let power = (c - 0.25 * (l - r) * shift).exp();
    Some(Peak {
        frequency_hz: (k as f64 + shift) * df,
        power,
        snr: power / floor(k),
    })
}

/// σ_f of a peak's frequency: the Cramér-Rao bound of a sinusoid's
/// frequency in white noise (Rife & Boorstyn 1974), σ_f = √6/(2π T √SNR)
/// for a record of T seconds whose periodogram peak stands SNR above the
/// noise (that SNR is N times the per-sample one), widened by 1.2 for the
/// Hann taper's loss.
pub fn frequency_sigma(duration_s: f64, snr: f64) -> f64 {
    1.2 * 6f64.sqrt() / (std::f64::consts::TAU * duration_s * snr.max(1.0).sqrt())
}
