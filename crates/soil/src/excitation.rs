//! Base excitation: horizontal base acceleration histories and their exact integrals.
//!
//! - [`Excitation::Sines`]: a sum of sines a(t) = e(t) sum_c A_c sin(2 pi f_c t + phi_c) under a
//!   common trapezoidal envelope e(t) (linear ramp-up from 0 to 1, plateau, linear ramp-down to
//!   0). A linear ramp keeps the acceleration continuous and its integrals closed-form:
//!   with e = p + q t on a piece and theta = w t + phi,
//!   V(t) = A [-p cos(theta)/w + q (sin(theta)/w^2 - t cos(theta)/w)] and
//!   U(t) = A [-p sin(theta)/w^2 - q (2 cos(theta)/w^3 + t sin(theta)/w^2)]
//!   are antiderivatives of the acceleration and of V.
//! - [`Excitation::Record`]: a recorded history, piecewise linear between samples (integrated
//!   exactly: trapezoidal velocity, cubic displacement), read from a PEER NGA `.AT2` file or a
//!   two-column CSV, with baseline correction and resampling.
//!
//! Before t = 0 everything is zero; after the end the acceleration is zero and the base keeps
//! its final velocity.

use std::io::BufRead;

use glam::DVec3;
use quicksand_dem::WallMotion;
use serde::{Deserialize, Serialize};

use crate::{SoilError, STANDARD_GRAVITY_M_S2};

/// One sine of a sum.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SineComponent {
    /// Acceleration amplitude (g, standard gravity), finite.
    pub amplitude_g: f64,
    /// Frequency (Hz), > 0.
    pub frequency_hz: f64,
    /// Phase (rad), finite.
    pub phase_rad: f64,
}

/// A base acceleration history along one horizontal direction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Excitation {
    /// Sum of sines under a trapezoidal envelope.
    Sines {
        /// The components, at least one.
        components: Vec<SineComponent>,
        /// Total duration (s), > 0.
        duration_s: f64,
        /// Linear ramp-up time (s), >= 0.
        ramp_up_s: f64,
        /// Linear ramp-down time (s), >= 0; ramp_up_s + ramp_down_s <= duration_s.
        ramp_down_s: f64,
    },
    /// A recorded history.
    Record(AccelerationRecord),
}

/// Piecewise-linear acceleration samples starting at t = 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AccelerationRecord {
    /// Sample times (s): first 0, strictly increasing.
    pub times_s: Vec<f64>,
    /// Accelerations (m/s^2), finite, one per time.
    pub acceleration_m_s2: Vec<f64>,
}

impl Excitation {
    /// A sine of `cycles` periods, the first `ramp_up_cycles` and last `ramp_down_cycles` of
    /// them under linear ramps (the seed paper's input is a uniform sine; 1-2 ramp cycles are
    /// common shaking-table practice to avoid the velocity jump of an abrupt start).
    pub fn sine(
        amplitude_g: f64,
        frequency_hz: f64,
        cycles: f64,
        ramp_up_cycles: f64,
        ramp_down_cycles: f64,
    ) -> Result<Self, SoilError> {
        if !(frequency_hz > 0.0 && frequency_hz.is_finite()) {
            return Err(SoilError::InvalidParameter {
                name: "frequency_hz",
                value: frequency_hz,
                reason: "must be finite and > 0",
            });
        }
        let period = 1.0 / frequency_hz;
        let e = Excitation::Sines {
            components: vec![SineComponent {
                amplitude_g,
                frequency_hz,
                phase_rad: 0.0,
            }],
            duration_s: cycles * period,
            ramp_up_s: ramp_up_cycles * period,
            ramp_down_s: ramp_down_cycles * period,
        };
        e.validate()?;
        Ok(e)
    }

    /// Checks the documented ranges.
    pub fn validate(&self) -> Result<(), SoilError> {
        match self {
            Excitation::Sines {
                components,
                duration_s,
                ramp_up_s,
                ramp_down_s,
            } => {
                if components.is_empty() {
                    return Err(SoilError::InvalidRequest(
                        "a sum of sines needs at least one component".into(),
                    ));
                }
                for c in components {
                    if !(c.frequency_hz > 0.0 && c.frequency_hz.is_finite()) {
                        return Err(SoilError::InvalidParameter {
                            name: "frequency_hz",
                            value: c.frequency_hz,
                            reason: "must be finite and > 0",
                        });
                    }
                    if !c.amplitude_g.is_finite() || !c.phase_rad.is_finite() {
                        return Err(SoilError::InvalidRequest(
                            "sine amplitude_g and phase_rad must be finite".into(),
                        ));
                    }
                }
                if !(*duration_s > 0.0 && duration_s.is_finite()) {
                    return Err(SoilError::InvalidParameter {
                        name: "duration_s",
                        value: *duration_s,
                        reason: "must be finite and > 0",
                    });
                }
                for (name, v) in [("ramp_up_s", *ramp_up_s), ("ramp_down_s", *ramp_down_s)] {
                    if !(v >= 0.0 && v.is_finite()) {
                        return Err(SoilError::InvalidParameter {
                            name,
                            value: v,
                            reason: "must be finite and >= 0",
                        });
                    }
                }
                if ramp_up_s + ramp_down_s > duration_s * (1.0 + 1e-12) {
                    return Err(SoilError::InvalidRequest(format!(
                        "ramps ({ramp_up_s} s + {ramp_down_s} s) longer than the duration \
                         {duration_s} s"
                    )));
                }
                Ok(())
            }
            Excitation::Record(r) => r.validate(),
        }
    }

    /// Duration of the shaking (s).
    pub fn duration_s(&self) -> f64 {
        match self {
            Excitation::Sines { duration_s, .. } => *duration_s,
            Excitation::Record(r) => r.duration_s(),
        }
    }

    /// Base acceleration (m/s^2) at `t_s`.
    pub fn acceleration_m_s2(&self, t_s: f64) -> f64 {
        self.state(t_s).0
    }

    /// Base velocity (m/s) at `t_s`, the exact integral of the acceleration from 0.
    pub fn velocity_m_s(&self, t_s: f64) -> f64 {
        self.state(t_s).1
    }

    /// Base displacement (m) at `t_s`, the exact integral of the velocity from 0.
    pub fn displacement_m(&self, t_s: f64) -> f64 {
        self.state(t_s).2
    }

    /// (acceleration m/s^2, velocity m/s, displacement m) at `t_s`.
    pub fn state(&self, t_s: f64) -> (f64, f64, f64) {
        if !(t_s > 0.0) {
            return (0.0, 0.0, 0.0);
        }
        match self {
            Excitation::Sines {
                components,
                duration_s,
                ramp_up_s,
                ramp_down_s,
            } => sines_state(components, *duration_s, *ramp_up_s, *ramp_down_s, t_s),
            Excitation::Record(r) => {
                let (v, u) = r.integrate();
                r.state_with(&v, &u, t_s)
            }
        }
    }

    /// The excitation with its record integrals precomputed, for evaluation at every step of a
    /// run (a record's [`Excitation::state`] integrates the whole record on each call).
    pub fn prepared(&self) -> Result<PreparedExcitation, SoilError> {
        self.validate()?;
        let (v, u) = match self {
            Excitation::Record(r) => r.integrate(),
            Excitation::Sines { .. } => (Vec::new(), Vec::new()),
        };
        Ok(PreparedExcitation {
            excitation: self.clone(),
            velocity_m_s: v,
            displacement_m: u,
        })
    }

    /// Largest |acceleration| (m/s^2): of the samples for a record; of the envelope times the
    /// sum of |amplitudes| bound, refined on a fine grid, for sines.
    pub fn peak_acceleration_m_s2(&self) -> f64 {
        match self {
            Excitation::Record(r) => r
                .acceleration_m_s2
                .iter()
                .fold(0.0, |m, a| f64::max(m, a.abs())),
            Excitation::Sines {
                components,
                duration_s,
                ..
            } => {
                let f_max = components
                    .iter()
                    .fold(0.0, |m, c| f64::max(m, c.frequency_hz));
                let n = ((duration_s * f_max * 200.0).ceil() as usize).clamp(100, 2_000_000);
                (0..=n)
                    .map(|k| {
                        self.acceleration_m_s2(duration_s * k as f64 / n as f64)
                            .abs()
                    })
                    .fold(0.0, f64::max)
            }
        }
    }

    /// Samples the acceleration every `dt_s` from 0 to the duration (the last sample at the
    /// largest multiple of dt_s not beyond it).
    pub fn resample(&self, dt_s: f64) -> Result<AccelerationRecord, SoilError> {
        if !(dt_s > 0.0 && dt_s.is_finite()) {
            return Err(SoilError::InvalidParameter {
                name: "dt_s",
                value: dt_s,
                reason: "must be finite and > 0",
            });
        }
        let n = (self.duration_s() / dt_s * (1.0 + 1e-12)).floor();
        if n > 1e8 {
            return Err(SoilError::InvalidRequest(format!(
                "resampling at {dt_s} s gives {n} samples (more than 1e8)"
            )));
        }
        let n = (n as usize).max(1);
        let times: Vec<f64> = (0..=n).map(|k| k as f64 * dt_s).collect();
        let acc = times.iter().map(|&t| self.acceleration_m_s2(t)).collect();
        Ok(AccelerationRecord {
            times_s: times,
            acceleration_m_s2: acc,
        })
    }

    /// The base displacement along `direction` (normalised) as a grain-solver wall motion
    /// sampled every `dt_s` (for a base moved in the laboratory frame).
    pub fn wall_motion(&self, direction: DVec3, dt_s: f64) -> Result<WallMotion, SoilError> {
        let len = direction.length();
        if !(len > 0.0 && len.is_finite()) {
            return Err(SoilError::InvalidRequest(
                "direction must be non-zero and finite".into(),
            ));
        }
        let r = self.resample(dt_s)?;
        let dir = direction / len;
        Ok(WallMotion::Table {
            displacements_m: r
                .times_s
                .iter()
                .map(|&t| dir * self.displacement_m(t))
                .collect(),
            times_s: r.times_s,
        })
    }

    /// The same shaking at model scale in a centrifuge at `g_level` N: time / N, frequency x N,
    /// acceleration x N (see [`crate::scaling::Centrifuge`]).
    pub fn to_model_scale(&self, g_level: f64) -> Result<Self, SoilError> {
        let c = crate::scaling::Centrifuge::new(g_level)?;
        let n = c.g_level;
        Ok(match self {
            Excitation::Sines {
                components,
                duration_s,
                ramp_up_s,
                ramp_down_s,
            } => Excitation::Sines {
                components: components
                    .iter()
                    .map(|s| SineComponent {
                        amplitude_g: s.amplitude_g * n,
                        frequency_hz: s.frequency_hz * n,
                        phase_rad: s.phase_rad,
                    })
                    .collect(),
                duration_s: duration_s / n,
                ramp_up_s: ramp_up_s / n,
                ramp_down_s: ramp_down_s / n,
            },
            Excitation::Record(r) => Excitation::Record(AccelerationRecord {
                times_s: r.times_s.iter().map(|t| t / n).collect(),
                acceleration_m_s2: r.acceleration_m_s2.iter().map(|a| a * n).collect(),
            }),
        })
    }
}

impl Excitation {
    /// The period of the dominant component (s): the largest-amplitude sine, or, for a record,
    /// the duration over the number of zero crossings halved. The loading period of the
    /// column's drainage numbers and of `quicksand check`'s estimates.
    pub fn dominant_period_s(&self) -> f64 {
        match self {
            Excitation::Sines { components, .. } => components
                .iter()
                .max_by(|a, b| a.amplitude_g.abs().total_cmp(&b.amplitude_g.abs()))
                .map_or(1.0, |c| 1.0 / c.frequency_hz),
            Excitation::Record(r) => {
                let a = &r.acceleration_m_s2;
                let crossings = a.windows(2).filter(|w| w[0] * w[1] < 0.0).count().max(2);
                2.0 * r.duration_s() / crossings as f64
            }
        }
    }
}

/// An excitation ready for repeated evaluation (see [`Excitation::prepared`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PreparedExcitation {
    excitation: Excitation,
    velocity_m_s: Vec<f64>,
    displacement_m: Vec<f64>,
}

impl PreparedExcitation {
    /// Largest |base velocity| (m/s) over `[0, duration_s]`, sampled at 2,000 points.
    pub fn peak_velocity_m_s(&self, duration_s: f64) -> f64 {
        (0..=2000)
            .map(|k| self.state(duration_s * k as f64 / 2000.0).1.abs())
            .fold(0.0, f64::max)
    }

    /// (acceleration m/s^2, velocity m/s, displacement m) at `t_s`, as [`Excitation::state`].
    pub fn state(&self, t_s: f64) -> (f64, f64, f64) {
        match &self.excitation {
            Excitation::Record(r) => r.state_with(&self.velocity_m_s, &self.displacement_m, t_s),
            e => e.state(t_s),
        }
    }

    /// The excitation.
    pub fn excitation(&self) -> &Excitation {
        &self.excitation
    }
}

/// Antiderivatives (F1 of a, F2 of F1) of A (p + q t) sin(w t + phi).
fn primitives(a: f64, w: f64, phi: f64, p: f64, q: f64, t: f64) -> (f64, f64) {
    let th = w * t + phi;
    let (s, c) = th.sin_cos();
    let f1 = a * (-p * c / w + q * (s / (w * w) - t * c / w));
    let f2 = a * (-p * s / (w * w) - q * (2.0 * c / (w * w * w) + t * s / (w * w)));
    (f1, f2)
}

fn sines_state(
    comps: &[SineComponent],
    duration: f64,
    up: f64,
    down: f64,
    t: f64,
) -> (f64, f64, f64) {
    // Envelope pieces (start, end, p, q) with e = p + q t.
    let mut pieces: Vec<(f64, f64, f64, f64)> = Vec::with_capacity(3);
    if up > 0.0 {
        pieces.push((0.0, up, 0.0, 1.0 / up));
    }
    if duration - down > up {
        pieces.push((up, duration - down, 1.0, 0.0));
    }
    if down > 0.0 {
        pieces.push((duration - down, duration, duration / down, -1.0 / down));
    }
    let (mut v0, mut u0) = (0.0, 0.0);
    for &(t0, t1, p, q) in &pieces {
        let te = t.min(t1);
        let (mut dv, mut du) = (0.0, 0.0);
        for c in comps {
            let amp = c.amplitude_g * STANDARD_GRAVITY_M_S2;
            let w = 2.0 * std::f64::consts::PI * c.frequency_hz;
            let (f1a, f2a) = primitives(amp, w, c.phase_rad, p, q, t0);
            let (f1b, f2b) = primitives(amp, w, c.phase_rad, p, q, te);
            dv += f1b - f1a;
            du += f2b - f2a - f1a * (te - t0);
        }
        let u1 = u0 + v0 * (te - t0) + du;
        let v1 = v0 + dv;
        if t <= t1 {
            let e = p + q * t;
            let a: f64 = comps
                .iter()
                .map(|c| {
                    c.amplitude_g
                        * STANDARD_GRAVITY_M_S2
                        * (2.0 * std::f64::consts::PI * c.frequency_hz * t + c.phase_rad).sin()
                })
                .sum();
            return (e * a, v1, u1);
        }
        v0 = v1;
        u0 = u1;
    }
    (0.0, v0, u0 + v0 * (t - duration))
}

impl AccelerationRecord {
    /// A record sampled every `dt_s` from t = 0.
    pub fn uniform(dt_s: f64, acceleration_m_s2: Vec<f64>) -> Result<Self, SoilError> {
        if !(dt_s > 0.0 && dt_s.is_finite()) {
            return Err(SoilError::InvalidParameter {
                name: "dt_s",
                value: dt_s,
                reason: "must be finite and > 0",
            });
        }
        let r = Self {
            times_s: (0..acceleration_m_s2.len())
                .map(|k| k as f64 * dt_s)
                .collect(),
            acceleration_m_s2,
        };
        r.validate()?;
        Ok(r)
    }

    /// A Ricker wavelet (Ricker 1943; the negated second derivative of a Gaussian), the usual
    /// broadband pulse for site-response checks: a(t) = A (1 - 2 pi^2 f^2 s^2) exp(-pi^2 f^2
    /// s^2), s = t - 1.5 / f, over 3 / f sampled 100 times per 1 / f. Its spectrum peaks at f and
    /// spans about 0.3 f to 2.5 f (above 5 % of the peak); its velocity and displacement return
    /// to zero (the truncated tails are exp(-2.25 pi^2) = 2e-10 of the peak).
    pub fn ricker(peak_m_s2: f64, frequency_hz: f64) -> Result<Self, SoilError> {
        if !(frequency_hz > 0.0 && frequency_hz.is_finite()) {
            return Err(SoilError::InvalidParameter {
                name: "peak_frequency_hz",
                value: frequency_hz,
                reason: "must be finite and > 0",
            });
        }
        if !peak_m_s2.is_finite() {
            return Err(SoilError::InvalidParameter {
                name: "amplitude",
                value: peak_m_s2,
                reason: "must be finite",
            });
        }
        let dt = 0.01 / frequency_hz;
        let t0 = 1.5 / frequency_hz;
        let a = (0..=300)
            .map(|k| {
                let x = (std::f64::consts::PI * frequency_hz * (k as f64 * dt - t0)).powi(2);
                peak_m_s2 * (1.0 - 2.0 * x) * (-x).exp()
            })
            .collect();
        Self::uniform(dt, a)
    }

    /// Checks: at least two samples, equal lengths, first time 0, strictly increasing finite
    /// times, finite accelerations.
    pub fn validate(&self) -> Result<(), SoilError> {
        if self.times_s.len() != self.acceleration_m_s2.len() {
            return Err(SoilError::InvalidRequest(format!(
                "{} times but {} accelerations",
                self.times_s.len(),
                self.acceleration_m_s2.len()
            )));
        }
        if self.times_s.len() < 2 {
            return Err(SoilError::InvalidRequest(
                "a record needs at least two samples".into(),
            ));
        }
        if self.times_s[0] != 0.0 {
            return Err(SoilError::InvalidRequest(format!(
                "a record starts at t = 0, got {} s",
                self.times_s[0]
            )));
        }
        if self
            .times_s
            .windows(2)
            .any(|w| !(w[1] > w[0]) || !w[1].is_finite())
        {
            return Err(SoilError::InvalidRequest(
                "record times must be finite and strictly increasing".into(),
            ));
        }
        if self.acceleration_m_s2.iter().any(|a| !a.is_finite()) {
            return Err(SoilError::InvalidRequest(
                "record accelerations must be finite".into(),
            ));
        }
        Ok(())
    }

    /// Duration (s): the last sample time.
    pub fn duration_s(&self) -> f64 {
        self.times_s.last().copied().unwrap_or(0.0)
    }

    /// Velocity (m/s) and displacement (m) at every sample, exact for the piecewise-linear
    /// acceleration.
    pub fn integrate(&self) -> (Vec<f64>, Vec<f64>) {
        let n = self.times_s.len();
        let (mut v, mut u) = (vec![0.0; n], vec![0.0; n]);
        for k in 1..n {
            let h = self.times_s[k] - self.times_s[k - 1];
            let (a0, a1) = (self.acceleration_m_s2[k - 1], self.acceleration_m_s2[k]);
            v[k] = v[k - 1] + 0.5 * h * (a0 + a1);
            u[k] = u[k - 1] + v[k - 1] * h + h * h * (2.0 * a0 + a1) / 6.0;
        }
        (v, u)
    }

    fn state_with(&self, v: &[f64], u: &[f64], t: f64) -> (f64, f64, f64) {
        let n = self.times_s.len();
        if n == 0 || v.len() != n || u.len() != n || !(t > 0.0) {
            return (0.0, 0.0, 0.0);
        }
        let end = self.duration_s();
        if t >= end {
            let k = n - 1;
            let a = if t == end {
                self.acceleration_m_s2[k]
            } else {
                0.0
            };
            return (a, v[k], u[k] + v[k] * (t - end));
        }
        let k = self.times_s.partition_point(|&x| x <= t).saturating_sub(1);
        let h = self.times_s[k + 1] - self.times_s[k];
        let s = t - self.times_s[k];
        let (a0, a1) = (self.acceleration_m_s2[k], self.acceleration_m_s2[k + 1]);
        let slope = (a1 - a0) / h;
        (
            a0 + slope * s,
            v[k] + a0 * s + 0.5 * slope * s * s,
            u[k] + v[k] * s + 0.5 * a0 * s * s + slope * s * s * s / 6.0,
        )
    }

    /// Baseline correction: subtracts from the acceleration the line b0 + b1 t (its mean offset
    /// and linear drift) whose integral b0 t + b1 t^2 / 2 is the least-squares fit of the
    /// velocity (trapezoid-weighted), constrained to the velocity at the end, so that the
    /// corrected velocity starts and ends at zero (the quadratic velocity baseline of
    /// Boore 2001, BSSA 91:1199, in its simplest form; no filtering).
    pub fn baseline_corrected(&self) -> Result<Self, SoilError> {
        self.validate()?;
        let (v, _) = self.integrate();
        let t = &self.times_s;
        let n = t.len();
        let big_t = t[n - 1];
        let v_end = v[n - 1];
        let (mut num, mut den) = (0.0, 0.0);
        for k in 0..n {
            let w = 0.5
                * (if k > 0 { t[k] - t[k - 1] } else { 0.0 }
                    + if k + 1 < n { t[k + 1] - t[k] } else { 0.0 });
            let g = 0.5 * t[k] * (t[k] - big_t);
            let h = v[k] - v_end * t[k] / big_t;
            num += w * h * g;
            den += w * g * g;
        }
        let b1 = if den > 0.0 { num / den } else { 0.0 };
        let b0 = (v_end - 0.5 * b1 * big_t * big_t) / big_t;
        Ok(Self {
            times_s: t.clone(),
            acceleration_m_s2: self
                .acceleration_m_s2
                .iter()
                .zip(t)
                .map(|(a, tk)| a - b0 - b1 * tk)
                .collect(),
        })
    }

    /// The record scaled by `factor` (e.g. to a target peak acceleration).
    pub fn scaled(&self, factor: f64) -> Self {
        Self {
            times_s: self.times_s.clone(),
            acceleration_m_s2: self.acceleration_m_s2.iter().map(|a| a * factor).collect(),
        }
    }
}

const AT2: &str = "AT2 record";
const ACC_CSV: &str = "acceleration CSV";

fn perr(what: &'static str, line: usize, message: impl Into<String>) -> SoilError {
    SoilError::Parse {
        what,
        line,
        message: message.into(),
    }
}

/// A record refused as a whole (line 0), keeping the reason as the source.
fn invalid_record(what: &'static str, e: SoilError) -> SoilError {
    SoilError::InvalidRecord {
        what,
        line: 0,
        source: Box::new(e),
    }
}

fn read_lines(r: impl BufRead, what: &'static str) -> Result<Vec<String>, SoilError> {
    r.lines()
        .enumerate()
        .map(|(k, l)| {
            l.map_err(|source| SoilError::Io {
                what,
                line: k + 1,
                source,
            })
        })
        .collect()
}

/// Parses the number after `key` and an optional `=` in `text` (e.g. `NPTS=  3930,`).
fn keyed_number(text: &str, key: &str) -> Option<String> {
    let upper = text.to_ascii_uppercase();
    let at = upper.find(key)? + key.len();
    let rest = text[at..].trim_start().strip_prefix('=')?.trim_start();
    let end = rest
        .find(|c: char| !(c.is_ascii_digit() || "+-.eE".contains(c)))
        .unwrap_or(rest.len());
    Some(rest[..end].to_string())
}

/// Reads a PEER NGA `.AT2` acceleration file: three header lines (title, event and station,
/// `ACCELERATION TIME SERIES IN UNITS OF G`), a fourth with the count and step in either the
/// NGA-West2 form `NPTS=  3930, DT=   .0100 SEC` or the older `3930   0.0100   NPTS, DT`, then
/// the values separated by blanks, any number per line. The number of values must equal NPTS.
/// Units: G (standard gravity), CM/S^2 (CM/S/S, CM/SEC/SEC, GAL) or M/S^2.
pub fn read_at2(r: impl BufRead) -> Result<AccelerationRecord, SoilError> {
    let lines = read_lines(r, AT2)?;
    if lines.len() < 4 {
        return Err(perr(
            AT2,
            lines.len(),
            "an AT2 file has four header lines before the data",
        ));
    }
    let units = lines[2].to_ascii_uppercase();
    if units.contains("VELOCITY") || units.contains("DISPLACEMENT") {
        return Err(perr(
            AT2,
            3,
            format!("not an acceleration record: `{}`", lines[2].trim()),
        ));
    }
    let scale = if units.contains("UNITS OF G") {
        STANDARD_GRAVITY_M_S2
    } else if ["CM/S/S", "CM/S^2", "CM/SEC/SEC", "CM/SEC^2", "CM/S2", "GAL"]
        .iter()
        .any(|u| units.contains(u))
    {
        0.01
    } else if ["M/S/S", "M/S^2", "M/SEC/SEC", "M/S2"]
        .iter()
        .any(|u| units.contains(u))
    {
        1.0
    } else {
        return Err(perr(
            AT2,
            3,
            format!(
                "no acceleration unit found (expected e.g. `UNITS OF G`): `{}`",
                lines[2].trim()
            ),
        ));
    };
    let head = &lines[3];
    let (npts_text, dt_text) = match (keyed_number(head, "NPTS"), keyed_number(head, "DT")) {
        (Some(n), Some(d)) => (n, d),
        _ => {
            let mut it = head.split(|c: char| c.is_whitespace() || c == ',');
            let mut toks = it.by_ref().filter(|s| !s.is_empty());
            match (toks.next(), toks.next()) {
                (Some(a), Some(b)) => (a.to_string(), b.to_string()),
                _ => {
                    return Err(perr(
                        AT2,
                        4,
                        format!("expected `NPTS= n, DT= dt SEC`, got `{}`", head.trim()),
                    ))
                }
            }
        }
    };
    let npts: usize = npts_text.parse().map_err(|_| {
        perr(
            AT2,
            4,
            format!(
                "NPTS `{npts_text}` is not a whole number: `{}`",
                head.trim()
            ),
        )
    })?;
    let dt: f64 = dt_text
        .parse()
        .map_err(|_| perr(AT2, 4, format!("DT `{dt_text}` is not a number")))?;
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(perr(AT2, 4, format!("DT must be finite and > 0, got {dt}")));
    }
    if npts < 2 {
        return Err(perr(AT2, 4, format!("NPTS must be >= 2, got {npts}")));
    }
    let mut acc = Vec::with_capacity(npts.min(1 << 24));
    let mut last_line = 4;
    for (k, line) in lines.iter().enumerate().skip(4) {
        for tok in line.split_whitespace() {
            let v: f64 = tok
                .parse()
                .map_err(|_| perr(AT2, k + 1, format!("`{tok}` is not a number")))?;
            if !v.is_finite() {
                return Err(perr(AT2, k + 1, format!("`{tok}` is not finite")));
            }
            if acc.len() == npts {
                return Err(perr(
                    AT2,
                    k + 1,
                    format!("more values than the header's NPTS = {npts}"),
                ));
            }
            acc.push(v * scale);
            last_line = k + 1;
        }
    }
    if acc.len() != npts {
        return Err(perr(
            AT2,
            last_line,
            format!("{} values, the header says NPTS = {npts}", acc.len()),
        ));
    }
    AccelerationRecord::uniform(dt, acc).map_err(|e| invalid_record(AT2, e))
}

/// Reads a two-column CSV of time and acceleration. The header states the units: `time_s` and
/// `acceleration_m_s2` or `acceleration_g`. Blank lines and `#` comments are skipped; times
/// must be finite and strictly increasing and are shifted so that the first one is 0.
pub fn read_acceleration_csv(r: impl BufRead) -> Result<AccelerationRecord, SoilError> {
    let lines = read_lines(r, ACC_CSV)?;
    let mut scale: Option<f64> = None;
    let (mut times, mut acc) = (Vec::new(), Vec::new());
    for (k, raw) in lines.iter().enumerate() {
        let n = k + 1;
        let t = raw.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let cells: Vec<&str> = t.split(',').map(str::trim).collect();
        if cells.len() != 2 {
            return Err(perr(
                ACC_CSV,
                n,
                format!("expected 2 comma-separated columns, got {}", cells.len()),
            ));
        }
        let Some(s) = scale else {
            if !cells[0].eq_ignore_ascii_case("time_s") {
                return Err(perr(
                    ACC_CSV,
                    n,
                    format!("first column must be `time_s`, got `{}`", cells[0]),
                ));
            }
            scale = Some(match cells[1].to_ascii_lowercase().as_str() {
                "acceleration_m_s2" => 1.0,
                "acceleration_g" => STANDARD_GRAVITY_M_S2,
                other => {
                    return Err(perr(
                        ACC_CSV,
                        n,
                        format!(
                            "second column must be `acceleration_m_s2` or `acceleration_g`, got \
                             `{other}`"
                        ),
                    ))
                }
            });
            continue;
        };
        let mut vals = [0.0f64; 2];
        for (v, c) in vals.iter_mut().zip(&cells) {
            *v = c
                .parse()
                .map_err(|_| perr(ACC_CSV, n, format!("`{c}` is not a number")))?;
            if !v.is_finite() {
                return Err(perr(ACC_CSV, n, format!("`{c}` is not finite")));
            }
        }
        if let Some(&prev) = times.last() {
            if !(vals[0] > prev) {
                return Err(perr(
                    ACC_CSV,
                    n,
                    format!("time {} s does not increase (previous {prev} s)", vals[0]),
                ));
            }
        }
        times.push(vals[0]);
        acc.push(vals[1] * s);
    }
    if scale.is_none() {
        return Err(perr(ACC_CSV, 0, "empty file: no header line"));
    }
    if times.len() < 2 {
        return Err(perr(ACC_CSV, lines.len(), "fewer than two samples"));
    }
    let t0 = times[0];
    let times: Vec<f64> = times.iter().map(|t| t - t0).collect();
    if times.windows(2).any(|w| !(w[1] > w[0])) {
        return Err(perr(
            ACC_CSV,
            0,
            "times too close to be told apart after shifting the start to 0",
        ));
    }
    let r = AccelerationRecord {
        times_s: times,
        acceleration_m_s2: acc,
    };
    r.validate().map_err(|e| invalid_record(ACC_CSV, e))?;
    Ok(r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::f64::consts::PI;

    const G: f64 = STANDARD_GRAVITY_M_S2;

    /// Velocity and displacement by composite Simpson integration of `a` on a fine grid.
    fn numeric(a: impl Fn(f64) -> f64, t: f64, n: usize) -> (f64, f64) {
        let h = t / n as f64;
        let mut v = vec![0.0; n + 1];
        for k in 0..n {
            let (t0, t1) = (k as f64 * h, (k + 1) as f64 * h);
            v[k + 1] = v[k] + h / 6.0 * (a(t0) + 4.0 * a(0.5 * (t0 + t1)) + a(t1));
        }
        let mut u = 0.0;
        for k in 0..n {
            // Velocity at the midpoint by the same Simpson rule over half a step.
            let t0 = k as f64 * h;
            let tm = t0 + 0.5 * h;
            let vm = v[k] + h / 12.0 * (a(t0) + 4.0 * a(t0 + 0.25 * h) + a(tm));
            u += h / 6.0 * (v[k] + 4.0 * vm + v[k + 1]);
        }
        (v[n], u)
    }

    #[test]
    fn ricker_pulse_peaks_at_its_frequency_and_ends_at_rest() {
        let (a, f) = (2.0, 40.0);
        let r = AccelerationRecord::ricker(a, f).unwrap();
        let mid = r.acceleration_m_s2.len() / 2;
        assert!((r.acceleration_m_s2[mid] - a).abs() < 1e-12);
        let (v, d) = r.integrate();
        let vmax = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let dmax = d.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        // Trapezoid integration of 300 samples: rest within 1e-6 of the peaks.
        assert!(
            v.last().unwrap().abs() < 1e-6 * vmax,
            "{}",
            v.last().unwrap()
        );
        assert!(
            d.last().unwrap().abs() < 1e-6 * dmax,
            "{}",
            d.last().unwrap()
        );
        // |A(f')| of a Ricker pulse peaks at f' = f (its spectrum is f'^2 exp(-f'^2 / f^2)).
        let t = &r.times_s;
        let x = &r.acceleration_m_s2;
        let amp = |g: f64| crate::layers::fourier_amplitude(t, x, g);
        assert!(amp(f) > amp(0.9 * f) && amp(f) > amp(1.1 * f));
        assert!(AccelerationRecord::ricker(1.0, 0.0).is_err());
    }

    #[test]
    fn plain_sine_matches_the_closed_form() {
        let (a, f) = (0.2, 2.0);
        let e = Excitation::sine(a, f, 5.0, 0.0, 0.0).unwrap();
        let w = 2.0 * PI * f;
        let amp = a * G;
        for t in [0.01, 0.3, 1.234, 2.5] {
            let v = amp / w * (1.0 - (w * t).cos());
            let u = amp / w * (t - (w * t).sin() / w);
            assert!((e.velocity_m_s(t) - v).abs() < 1e-12 * amp / w);
            assert!((e.displacement_m(t) - u).abs() < 1e-12 * amp / w);
            assert!((e.acceleration_m_s2(t) - amp * (w * t).sin()).abs() < 1e-12 * amp);
        }
        // After the end: no acceleration, constant velocity (zero after whole cycles).
        let (acc, v, u) = e.state(3.0);
        assert_eq!(acc, 0.0);
        assert!(v.abs() < 1e-12);
        assert!((u - amp / w * 2.5).abs() < 1e-12);
    }

    #[test]
    fn ramped_sum_of_sines_integrals_match_simpson() {
        let e = Excitation::Sines {
            components: vec![
                SineComponent {
                    amplitude_g: 0.1,
                    frequency_hz: 1.5,
                    phase_rad: 0.3,
                },
                SineComponent {
                    amplitude_g: 0.05,
                    frequency_hz: 4.0,
                    phase_rad: -1.0,
                },
            ],
            duration_s: 4.0,
            ramp_up_s: 1.0,
            ramp_down_s: 1.5,
        };
        e.validate().unwrap();
        let a = |t: f64| e.acceleration_m_s2(t);
        for t in [0.5, 1.0, 2.2, 3.0, 3.9, 4.0, 5.0] {
            let (v, u) = numeric(a, t, 20_000);
            assert!((e.velocity_m_s(t) - v).abs() < 1e-9, "v at {t}");
            assert!((e.displacement_m(t) - u).abs() < 1e-9, "u at {t}");
        }
        // The envelope: zero at both ends, continuous.
        assert_eq!(e.acceleration_m_s2(0.0), 0.0);
        assert!(e.acceleration_m_s2(4.0).abs() < 1e-12);
        assert!((e.acceleration_m_s2(1.0 - 1e-9) - e.acceleration_m_s2(1.0 + 1e-9)).abs() < 1e-6);
    }

    #[test]
    fn symmetric_ramped_sine_returns_to_rest() {
        // Whole cycles with ramps of whole cycles: the velocity returns to zero at the end
        // (each ramp's velocity integral cancels over whole cycles).
        let e = Excitation::sine(0.3, 5.0, 10.0, 2.0, 2.0).unwrap();
        let v_end = e.velocity_m_s(e.duration_s());
        let v_scale = 0.3 * G / (2.0 * PI * 5.0);
        assert!(v_end.abs() < 1e-12 * v_scale.max(1.0), "{v_end}");
        let peak = e.peak_acceleration_m_s2();
        assert!((peak / (0.3 * G) - 1.0).abs() < 1e-3, "{peak}");
    }

    #[test]
    fn record_integration_is_exact_for_piecewise_linear_input() {
        let r = AccelerationRecord {
            times_s: vec![0.0, 0.5, 1.5, 2.0],
            acceleration_m_s2: vec![0.0, 2.0, -1.0, 0.5],
        };
        let e = Excitation::Record(r.clone());
        let prepared = e.prepared().unwrap();
        let a = |t: f64| e.acceleration_m_s2(t);
        let (_, v_end, u_end) = e.state(2.0);
        assert_eq!(e.state(3.0), (0.0, v_end, u_end + v_end));
        for t in [0.25, 0.5, 1.0, 1.9, 2.0] {
            assert_eq!(prepared.state(t), e.state(t));
            // Simpson is exact for the cubic displacement once the grid hits the kinks.
            let (v, u) = numeric(a, t, (t / 0.0005f64).round() as usize);
            assert!(
                (e.velocity_m_s(t) - v).abs() < 1e-9,
                "{t}: {} vs {v}",
                e.velocity_m_s(t)
            );
            assert!((e.displacement_m(t) - u).abs() < 1e-9);
        }
        let resampled = e.resample(0.25).unwrap();
        assert_eq!(resampled.times_s.len(), 9);
        assert!((resampled.acceleration_m_s2[1] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn baseline_correction_ends_at_rest_and_removes_an_offset() {
        // A cosine over whole cycles has zero mean velocity and ends at rest; add an offset
        // and a drift.
        let dt = 0.005;
        let clean: Vec<f64> = (0..=2000)
            .map(|k| 0.2 * G * (2.0 * PI * 2.0 * k as f64 * dt).cos())
            .collect();
        let dirty: Vec<f64> = clean
            .iter()
            .enumerate()
            .map(|(k, a)| a + 0.01 * G + 0.002 * G * k as f64 * dt)
            .collect();
        let r = AccelerationRecord::uniform(dt, dirty).unwrap();
        let (v_raw, _) = r.integrate();
        assert!(v_raw.last().unwrap().abs() > 1.0);
        let c = r.baseline_corrected().unwrap();
        let (v, _) = c.integrate();
        let v_peak = v.iter().fold(0.0, |m, x| f64::max(m, x.abs()));
        assert!(
            v.last().unwrap().abs() < 1e-12 * v_peak,
            "{}",
            v.last().unwrap()
        );
        // What remains is close to the clean sine.
        let err = c
            .acceleration_m_s2
            .iter()
            .zip(&clean)
            .fold(0.0, |m, (a, b)| f64::max(m, (a - b).abs()));
        assert!(err < 0.01 * 0.2 * G, "{err}");
    }

    #[test]
    fn model_scale_of_a_sine() {
        let e = Excitation::sine(0.2, 1.0, 10.0, 1.0, 1.0).unwrap();
        let m = e.to_model_scale(50.0).unwrap();
        assert!((m.duration_s() - 0.2).abs() < 1e-12);
        // Accelerations x N at times / N; velocities equal.
        for t in [1.3, 5.2, 9.5] {
            assert!((m.acceleration_m_s2(t / 50.0) - 50.0 * e.acceleration_m_s2(t)).abs() < 1e-9);
            assert!((m.velocity_m_s(t / 50.0) - e.velocity_m_s(t)).abs() < 1e-12);
            assert!((m.displacement_m(t / 50.0) - e.displacement_m(t) / 50.0).abs() < 1e-12);
        }
        assert!(e.to_model_scale(0.5).is_err());
    }

    #[test]
    fn wall_motion_follows_the_displacement() {
        let e = Excitation::sine(0.1, 2.0, 2.0, 0.5, 0.5).unwrap();
        let m = e.wall_motion(DVec3::new(2.0, 0.0, 0.0), 1e-3).unwrap();
        let (u, _) = m.state(0.61);
        assert!((u.x - e.displacement_m(0.61)).abs() < 1e-6);
        assert_eq!(u.y, 0.0);
    }

    const AT2_WEST2: &str = "PEER NGA STRONG MOTION DATABASE RECORD\n\
        Imperial Valley-06, 10/15/1979, El Centro Array #6, 140\n\
        ACCELERATION TIME SERIES IN UNITS OF G\n\
        NPTS=    7, DT=   .0100 SEC\n  \
        .1000000E-01  -.2000000E-01   0.3000000E-01  -.4000000E-01   .5000000E-01\n  \
        -.6000000E-01  .7000000E-01\n";

    #[test]
    fn at2_both_header_forms() {
        let r = read_at2(AT2_WEST2.as_bytes()).unwrap();
        assert_eq!(r.times_s.len(), 7);
        assert!((r.times_s[6] - 0.06).abs() < 1e-15);
        assert!((r.acceleration_m_s2[1] + 0.02 * G).abs() < 1e-15);
        let old = "PEER STRONG MOTION DATABASE RECORD. PROCESSING BY PACIFIC ENGINEERING.\n\
            IMPERIAL VALLEY 10/15/79 2316, EL CENTRO ARRAY #6, 140\n\
            ACCELERATION TIME HISTORY IN UNITS OF G\n \
            3     0.00500    NPTS, DT\n 1.0 2.0\n3.0\n";
        let r = read_at2(old.as_bytes()).unwrap();
        assert_eq!(r.acceleration_m_s2, vec![G, 2.0 * G, 3.0 * G]);
        assert!((r.times_s[2] - 0.01).abs() < 1e-15);
    }

    fn at2_line(text: &str) -> usize {
        match read_at2(text.as_bytes()) {
            Err(SoilError::Parse { line, .. }) => line,
            other => panic!("expected a parse error, got {other:?}"),
        }
    }

    #[test]
    fn at2_errors_name_the_line() {
        let count = AT2_WEST2.replace("NPTS=    7", "NPTS=    8");
        assert_eq!(at2_line(&count), 6);
        let fewer = AT2_WEST2.replace("NPTS=    7", "NPTS=    6");
        assert_eq!(at2_line(&fewer), 6);
        let bad = AT2_WEST2.replace("-.6000000E-01", "-.60x0000E-01");
        assert_eq!(at2_line(&bad), 6);
        let unit = AT2_WEST2.replace("UNITS OF G", "UNITS OF FURLONGS");
        assert_eq!(at2_line(&unit), 3);
        let vel = AT2_WEST2.replace("ACCELERATION", "VELOCITY");
        assert_eq!(at2_line(&vel), 3);
        let dt = AT2_WEST2.replace("DT=   .0100", "DT=   -.0100");
        assert_eq!(at2_line(&dt), 4);
        assert_eq!(at2_line("only\ntwo\n"), 2);
    }

    #[test]
    fn csv_record_in_g_and_si() {
        let r = read_acceleration_csv(
            "# test\ntime_s,acceleration_g\n1.0,0.1\n1.5, -0.2\n\n2.0,0\n".as_bytes(),
        )
        .unwrap();
        assert_eq!(r.times_s, vec![0.0, 0.5, 1.0]);
        assert!((r.acceleration_m_s2[1] + 0.2 * G).abs() < 1e-15);
        let r = read_acceleration_csv("time_s,acceleration_m_s2\n0,1\n0.1,2\n".as_bytes()).unwrap();
        assert_eq!(r.acceleration_m_s2, vec![1.0, 2.0]);
        let line = |s: &str| match read_acceleration_csv(s.as_bytes()) {
            Err(SoilError::Parse { line, .. }) => line,
            other => panic!("{other:?}"),
        };
        assert_eq!(line("time,acceleration_g\n0,1\n"), 1);
        assert_eq!(line("time_s,acceleration\n0,1\n"), 1);
        assert_eq!(line("time_s,acceleration_g\n0,1\n0,2\n"), 3);
        assert_eq!(line("time_s,acceleration_g\n0,1\n1,2,3\n"), 3);
        assert_eq!(line("time_s,acceleration_g\n0,1\n1,inf\n"), 3);
        assert_eq!(line("time_s,acceleration_g\n0,1\n"), 2);
        assert_eq!(line(""), 0);
    }

    proptest! {
        #[test]
        fn at2_never_panics(s in "\\PC{0,400}") {
            let _ = read_at2(s.as_bytes());
        }

        #[test]
        fn at2_never_panics_on_plausible_files(
            npts in "[0-9 .eE+-]{0,8}",
            dt in "[0-9 .eE+-]{0,8}",
            data in proptest::collection::vec("[0-9 .eE+-]{0,30}", 0..6),
        ) {
            let text = format!(
                "T\nE\nACCELERATION TIME SERIES IN UNITS OF G\nNPTS={npts}, DT={dt} SEC\n{}",
                data.join("\n")
            );
            if let Ok(r) = read_at2(text.as_bytes()) {
                prop_assert!(r.validate().is_ok());
            }
        }

        #[test]
        fn csv_never_panics(s in "\\PC{0,400}") {
            let _ = read_acceleration_csv(s.as_bytes());
        }

        #[test]
        fn csv_never_panics_on_plausible_files(
            rows in proptest::collection::vec("[0-9 .eE+,-]{0,20}", 0..8)
        ) {
            let text = format!("time_s,acceleration_g\n{}", rows.join("\n"));
            if let Ok(r) = read_acceleration_csv(text.as_bytes()) {
                prop_assert!(r.validate().is_ok());
                let _ = Excitation::Record(r).resample(0.01);
            }
        }

        #[test]
        fn sine_states_are_finite(
            a in -1.0f64..1.0, f in 0.1f64..50.0, cycles in 0.5f64..20.0, t in -1.0f64..100.0
        ) {
            let e = Excitation::sine(a, f, cycles, 0.25 * cycles, 0.25 * cycles).unwrap();
            let (x, v, u) = e.state(t);
            prop_assert!(x.is_finite() && v.is_finite() && u.is_finite());
        }
    }
}
