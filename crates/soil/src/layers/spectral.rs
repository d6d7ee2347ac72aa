//! Spectral analysis: Fourier amplitude of unevenly sampled records, amplitude smoothing
//! (moving average, Konno-Ohmachi) and the surface-to-base spectral ratio.

use serde::{Deserialize, Serialize};

use crate::SoilError;

/// Options of [`spectral_ratio`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SpectralOptions {
    /// Lowest frequency considered (Hz), >= 0.
    pub min_frequency_hz: f64,
    /// Highest frequency considered (Hz), > min; capped at the Nyquist frequency.
    pub max_frequency_hz: f64,
    /// Frequencies where the base amplitude is below this fraction of its maximum in the band
    /// are left out (the ratio of two small numbers is noise). Default 0.2: with 0.05 a Ricker
    /// pulse on the default column gave a spurious peak of 18 at the band's edge, 540 Hz, where
    /// the base held 5 % of its maximum, far above the resonance (4.4 at 282 Hz).
    pub base_threshold: f64,
    /// Smoothing of both amplitude spectra (over the band's bins) before the ratio. Default
    /// Konno-Ohmachi with b = 40, the usual choice in site-response and H/V practice.
    pub smoothing: SpectralSmoothing,
}

/// Smoothing of an amplitude spectrum.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum SpectralSmoothing {
    /// None.
    None,
    /// Centred moving average over `half_width_bins` bins either side (fewer at the band's ends).
    MovingAverage {
        /// Bins either side, >= 1.
        half_width_bins: usize,
    },
    /// Konno and Ohmachi (1998, BSSA 88:228), constant width on a logarithmic frequency axis:
    /// A_s(f_c) = sum_f W(f, f_c) A(f) / sum_f W(f, f_c), with
    /// W = [sin(b log10(f / f_c)) / (b log10(f / f_c))]^4 and W(f_c, f_c) = 1. A larger `b`
    /// smooths less: the window falls to half at log10(f / f_c) = +-1 / b, about +-6 % of f_c
    /// at b = 40.
    KonnoOhmachi {
        /// Bandwidth coefficient b (-), > 0.
        bandwidth: f64,
    },
}

impl SpectralOptions {
    /// The band [min, max] with the documented defaults.
    pub fn band(min_frequency_hz: f64, max_frequency_hz: f64) -> Self {
        Self {
            min_frequency_hz,
            max_frequency_hz,
            base_threshold: 0.2,
            smoothing: SpectralSmoothing::KonnoOhmachi { bandwidth: 40.0 },
        }
    }
}

/// The Konno-Ohmachi window W(f, f_c) of bandwidth coefficient `b` (see
/// [`SpectralSmoothing::KonnoOhmachi`]); frequencies > 0.
pub fn konno_ohmachi_weight(f_hz: f64, fc_hz: f64, b: f64) -> f64 {
    let x = b * (f_hz / fc_hz).log10();
    if x.abs() < 1e-6 {
        // sin(x) / x = 1 - x^2 / 6 + ...
        return (1.0 - x * x / 6.0).powi(4);
    }
    (x.sin() / x).powi(4)
}

impl SpectralSmoothing {
    /// The smoothed amplitudes `amp` at frequencies `freqs_hz` (> 0, increasing).
    pub fn apply(&self, freqs_hz: &[f64], amp: &[f64]) -> Vec<f64> {
        match *self {
            SpectralSmoothing::None => amp.to_vec(),
            SpectralSmoothing::MovingAverage { half_width_bins: m } => (0..amp.len())
                .map(|i| {
                    let (a, b) = (i.saturating_sub(m), (i + m).min(amp.len() - 1));
                    amp[a..=b].iter().sum::<f64>() / (b - a + 1) as f64
                })
                .collect(),
            SpectralSmoothing::KonnoOhmachi { bandwidth } => freqs_hz
                .iter()
                .map(|&fc| {
                    let (mut num, mut den) = (0.0, 0.0);
                    for (&f, &a) in freqs_hz.iter().zip(amp) {
                        let w = konno_ohmachi_weight(f, fc, bandwidth);
                        num += w * a;
                        den += w;
                    }
                    num / den
                })
                .collect(),
        }
    }
}

/// A spectral ratio |S(f)| / |B(f)| and its peak.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpectralRatio {
    /// Frequencies (Hz) of the retained bins.
    pub frequencies_hz: Vec<f64>,
    /// Ratio at each (-).
    pub ratio: Vec<f64>,
    /// Frequency of the largest ratio (Hz).
    pub peak_frequency_hz: f64,
    /// The largest ratio (-).
    pub peak_ratio: f64,
}

/// Fourier amplitude of samples `x` at times `t` for frequency `f_hz`: |sum x_j e^(-2 pi i f
/// t_j) w_j| with trapezoid-like weights w_j (the plain DFT times dt for uniform samples).
pub fn fourier_amplitude(t: &[f64], x: &[f64], f_hz: f64) -> f64 {
    let n = t.len().min(x.len());
    let (mut re, mut im) = (0.0, 0.0);
    for j in 0..n {
        let w = match (j.checked_sub(1), j + 1 < n) {
            (Some(a), true) => 0.5 * (t[j + 1] - t[a]),
            (None, true) => t[1] - t[0],
            (Some(a), false) => t[j] - t[a],
            (None, false) => 1.0,
        };
        let ph = -2.0 * std::f64::consts::PI * f_hz * t[j];
        re += w * x[j] * ph.cos();
        im += w * x[j] * ph.sin();
    }
    (re * re + im * im).sqrt()
}

/// Surface-to-base spectral ratio over the DFT frequencies k / T (T the record length plus one
/// mean step) in the band, the peak taken over bins where the base amplitude passes the
/// threshold.
pub fn spectral_ratio(
    times_s: &[f64],
    surface: &[f64],
    base: &[f64],
    options: &SpectralOptions,
) -> Result<SpectralRatio, SoilError> {
    let n = times_s.len();
    if n < 4 || surface.len() != n || base.len() != n {
        return Err(SoilError::InvalidRequest(format!(
            "spectral ratio needs >= 4 samples of equal length, got {n}, {}, {}",
            surface.len(),
            base.len()
        )));
    }
    if times_s.windows(2).any(|w| !(w[1] > w[0])) {
        return Err(SoilError::InvalidRequest(
            "spectral ratio times must increase strictly".into(),
        ));
    }
    if !(options.min_frequency_hz >= 0.0 && options.max_frequency_hz > options.min_frequency_hz) {
        return Err(SoilError::InvalidRequest(format!(
            "spectral band needs 0 <= min < max, got {} .. {}",
            options.min_frequency_hz, options.max_frequency_hz
        )));
    }
    if !(0.0..1.0).contains(&options.base_threshold) {
        return Err(SoilError::InvalidParameter {
            name: "base_threshold",
            value: options.base_threshold,
            reason: "must lie in [0, 1)",
        });
    }
    let dt = (times_s[n - 1] - times_s[0]) / (n - 1) as f64;
    let big_t = times_s[n - 1] - times_s[0] + dt;
    let nyquist = 0.5 / dt;
    let k_lo = (options.min_frequency_hz * big_t).ceil().max(1.0) as usize;
    let k_hi = (options.max_frequency_hz.min(nyquist) * big_t).floor() as usize;
    if k_hi < k_lo {
        return Err(SoilError::InvalidRequest(format!(
            "no DFT frequency (spacing {} Hz) in the band {} .. {} Hz",
            1.0 / big_t,
            options.min_frequency_hz,
            options.max_frequency_hz
        )));
    }
    let freqs: Vec<f64> = (k_lo..=k_hi).map(|k| k as f64 / big_t).collect();
    let t0 = times_s[0];
    let t: Vec<f64> = times_s.iter().map(|x| x - t0).collect();
    match options.smoothing {
        SpectralSmoothing::MovingAverage { half_width_bins: 0 } => {
            return Err(SoilError::InvalidParameter {
                name: "smoothing.half_width_bins",
                value: 0.0,
                reason: "must be >= 1 (use no smoothing instead)",
            })
        }
        SpectralSmoothing::KonnoOhmachi { bandwidth }
            if !(bandwidth > 0.0 && bandwidth.is_finite()) =>
        {
            return Err(SoilError::InvalidParameter {
                name: "smoothing.bandwidth",
                value: bandwidth,
                reason: "must be finite and > 0",
            })
        }
        _ => {}
    }
    let smooth = |v: Vec<f64>| options.smoothing.apply(&freqs, &v);
    let s_amp = smooth(
        freqs
            .iter()
            .map(|&f| fourier_amplitude(&t, surface, f))
            .collect(),
    );
    let b_amp = smooth(
        freqs
            .iter()
            .map(|&f| fourier_amplitude(&t, base, f))
            .collect(),
    );
    let b_max = b_amp.iter().fold(0.0, |m: f64, &x| m.max(x));
    if !(b_max > 0.0) {
        return Err(SoilError::InvalidRequest(
            "the base record has no energy in the band".into(),
        ));
    }
    let (mut fr, mut ra) = (Vec::new(), Vec::new());
    for ((f, s), b) in freqs.iter().zip(&s_amp).zip(&b_amp) {
        if *b >= options.base_threshold * b_max && *b > 0.0 {
            fr.push(*f);
            ra.push(s / b);
        }
    }
    let (mut pk_f, mut pk) = (fr[0], ra[0]);
    for (f, r) in fr.iter().zip(&ra) {
        if *r > pk {
            pk = *r;
            pk_f = *f;
        }
    }
    Ok(SpectralRatio {
        frequencies_hz: fr,
        ratio: ra,
        peak_frequency_hz: pk_f,
        peak_ratio: pk,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn spectral_ratio_of_known_sines() {
        let dt = 0.01;
        let t: Vec<f64> = (0..1000).map(|k| k as f64 * dt).collect();
        let s = |f: f64, a: f64, ph: f64| t.iter().map(move |&x| a * (2.0 * PI * f * x + ph).sin());
        let base: Vec<f64> = s(2.0, 1.0, 0.0)
            .zip(s(5.0, 1.0, 0.0))
            .zip(s(8.0, 1.0, 0.0))
            .map(|((a, b), c)| a + b + c)
            .collect();
        let surf: Vec<f64> = s(2.0, 1.5, 0.2)
            .zip(s(5.0, 4.0, 0.3))
            .zip(s(8.0, 0.5, -1.0))
            .map(|((a, b), c)| a + b + c)
            .collect();
        let mut plain = SpectralOptions::band(0.5, 20.0);
        plain.smoothing = SpectralSmoothing::None;
        let r = spectral_ratio(&t, &surf, &base, &plain).unwrap();
        assert!(
            (r.peak_frequency_hz - 5.0).abs() < 1e-9,
            "{}",
            r.peak_frequency_hz
        );
        assert!((r.peak_ratio - 4.0).abs() < 1e-6, "{}", r.peak_ratio);
        let at = |f: f64| {
            let i = r
                .frequencies_hz
                .iter()
                .position(|x| (x - f).abs() < 1e-9)
                .unwrap();
            r.ratio[i]
        };
        assert!((at(2.0) - 1.5).abs() < 1e-6);
        assert!((at(8.0) - 0.5).abs() < 1e-6);
        // Only the three excited bins pass the base threshold.
        assert_eq!(r.frequencies_hz.len(), 3);
        // Smoothing keeps the peak where it is.
        let mut o = SpectralOptions::band(0.5, 20.0);
        o.smoothing = SpectralSmoothing::MovingAverage { half_width_bins: 1 };
        o.base_threshold = 0.2;
        let r = spectral_ratio(&t, &surf, &base, &o).unwrap();
        assert!((r.peak_frequency_hz - 5.0).abs() < 0.11);
        assert!(spectral_ratio(&t[..3], &surf[..3], &base[..3], &o).is_err());
        assert!(spectral_ratio(&t, &surf, &base, &SpectralOptions::band(60.0, 70.0)).is_err());
    }

    /// The Konno-Ohmachi window: 1 at the centre, symmetric in log frequency, half at a log10
    /// distance of 1 / b (sin(1)^4 = 0.501); smoothing keeps a flat spectrum flat and a single
    /// line's peak in place; bad parameters are refused.
    #[test]
    fn konno_ohmachi_smoothing() {
        let b = 40.0;
        assert_eq!(konno_ohmachi_weight(7.0, 7.0, b), 1.0);
        let r = 1.37;
        let (up, down) = (
            konno_ohmachi_weight(7.0 * r, 7.0, b),
            konno_ohmachi_weight(7.0 / r, 7.0, b),
        );
        assert!((up - down).abs() < 1e-12 * up.max(1e-300), "{up} {down}");
        let half = konno_ohmachi_weight(7.0 * 10f64.powf(1.0 / b), 7.0, b);
        assert!((half - 1f64.sin().powi(4)).abs() < 1e-12, "{half}");
        let ko = SpectralSmoothing::KonnoOhmachi { bandwidth: b };
        let f: Vec<f64> = (1..=400).map(|k| k as f64 * 0.25).collect();
        let flat = ko.apply(&f, &vec![3.0; f.len()]);
        assert!(flat.iter().all(|a| (a - 3.0).abs() < 1e-12));
        let mut line = vec![0.0; f.len()];
        line[199] = 1.0;
        let smoothed = ko.apply(&f, &line);
        let peak = (0..f.len())
            .max_by(|&i, &j| smoothed[i].total_cmp(&smoothed[j]))
            .unwrap();
        assert_eq!(peak, 199);
        // A single line: the smoothed value at f_c is W(f_0, f_c) / sum_f W(f, f_c).
        for c in [150, 190, 199, 260] {
            let den: f64 = f.iter().map(|&x| konno_ohmachi_weight(x, f[c], b)).sum();
            let expected = konno_ohmachi_weight(f[199], f[c], b) / den;
            assert!((smoothed[c] - expected).abs() < 1e-15, "{c}");
        }
        let t: Vec<f64> = (0..100).map(|k| k as f64 * 0.01).collect();
        let x: Vec<f64> = t.iter().map(|t| (2.0 * PI * 5.0 * t).sin()).collect();
        for bad in [
            SpectralSmoothing::KonnoOhmachi { bandwidth: 0.0 },
            SpectralSmoothing::KonnoOhmachi {
                bandwidth: f64::NAN,
            },
            SpectralSmoothing::MovingAverage { half_width_bins: 0 },
        ] {
            let mut o = SpectralOptions::band(1.0, 20.0);
            o.smoothing = bad;
            assert!(spectral_ratio(&t, &x, &x, &o).is_err(), "{bad:?}");
        }
    }
}
