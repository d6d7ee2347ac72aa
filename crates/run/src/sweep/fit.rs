//! The liquefaction resistance curve CSR = a N_L^-b (Idriss and Boulanger 2008: b about 0.34
//! for clean sands) fitted to the runs of a sweep by least squares in log-log space, and the
//! scatter of N_L at each CSR (over seeds, for instance).

use serde::Serialize;

/// A fit of CSR = a N_L^-b: ln CSR = ln a - b ln N_L by ordinary least squares.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PowerLawFit {
    /// The CSR at one cycle (-).
    pub a: f64,
    /// The exponent (-); positive when N_L falls as CSR rises.
    pub b: f64,
    /// Coefficient of determination of the fit in log-log space (-), `None` when every CSR is
    /// the same (nothing to explain).
    pub r_squared: Option<f64>,
    /// Points fitted.
    pub points: usize,
}

/// Fits CSR = a N^-b to `(n, csr)` points; points with a non-finite or non-positive value are
/// left out. `None` when fewer than two distinct N remain (no slope to fit).
pub fn fit_power_law(points: &[(f64, f64)]) -> Option<PowerLawFit> {
    let logs: Vec<(f64, f64)> = points
        .iter()
        .filter(|(n, c)| n.is_finite() && c.is_finite() && *n > 0.0 && *c > 0.0)
        .map(|(n, c)| (n.ln(), c.ln()))
        .collect();
    let k = logs.len() as f64;
    if logs.len() < 2 {
        return None;
    }
    let mx = logs.iter().map(|p| p.0).sum::<f64>() / k;
    let my = logs.iter().map(|p| p.1).sum::<f64>() / k;
    let sxx: f64 = logs.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = logs.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let syy: f64 = logs.iter().map(|p| (p.1 - my).powi(2)).sum();
    let first = logs[0].0;
    if sxx <= 0.0 || logs.iter().all(|p| p.0 == first) {
        return None;
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let residual: f64 = logs
        .iter()
        .map(|p| (p.1 - intercept - slope * p.0).powi(2))
        .sum();
    Some(PowerLawFit {
        a: intercept.exp(),
        b: -slope,
        r_squared: (syy > 0.0).then(|| 1.0 - residual / syy),
        points: logs.len(),
    })
}

/// N_L of the runs at one CSR.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scatter {
    /// The cyclic stress ratio (-).
    pub csr: f64,
    /// Runs at this CSR.
    pub runs: usize,
    /// Runs that reached the criterion (a finite N_L).
    pub liquefied: usize,
    /// Mean N_L of those (cycles), `None` when none did.
    pub mean: Option<f64>,
    /// Sample standard deviation of N_L (cycles, n - 1 in the denominator), `None` below two.
    pub std_dev: Option<f64>,
    /// Smallest N_L (cycles).
    pub min: Option<f64>,
    /// Largest N_L (cycles).
    pub max: Option<f64>,
}

/// The scatter of N_L at each CSR of `points` `(csr, N_L)`, the CSRs in the order they first
/// appear; an N_L of `None` or not finite is a run that did not liquefy.
pub fn scatter_by_csr(points: &[(f64, Option<f64>)]) -> Vec<Scatter> {
    let mut csrs: Vec<f64> = Vec::new();
    for (c, _) in points {
        if c.is_finite() && !csrs.contains(c) {
            csrs.push(*c);
        }
    }
    csrs.into_iter()
        .map(|csr| {
            let here: Vec<Option<f64>> = points
                .iter()
                .filter(|(c, _)| *c == csr)
                .map(|(_, n)| n.filter(|v| v.is_finite()))
                .collect();
            let n: Vec<f64> = here.iter().flatten().copied().collect();
            let k = n.len() as f64;
            let mean = (!n.is_empty()).then(|| n.iter().sum::<f64>() / k);
            let std_dev = mean
                .filter(|_| n.len() >= 2)
                .map(|m| (n.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (k - 1.0)).sqrt());
            Scatter {
                csr,
                runs: here.len(),
                liquefied: n.len(),
                mean,
                std_dev,
                min: n.iter().copied().reduce(f64::min),
                max: n.iter().copied().reduce(f64::max),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fit_recovers_a_and_b_of_exact_and_scattered_points() {
        let (a, b) = (0.45, 0.34);
        let exact: Vec<(f64, f64)> = [1.5, 3.0, 7.0, 15.0, 40.0]
            .iter()
            .map(|&n: &f64| (n, a * n.powf(-b)))
            .collect();
        let f = fit_power_law(&exact).unwrap();
        assert!((f.a - a).abs() < 1e-12 && (f.b - b).abs() < 1e-12, "{f:?}");
        assert!((f.r_squared.unwrap() - 1.0).abs() < 1e-12);
        assert_eq!(f.points, 5);
        // Five "seeds" per CSR, N scattered by a factor exp(+-0.2) symmetric in ln N: the
        // least-squares line through the means in log space is the same line.
        let mut scattered = Vec::new();
        for &n in &[2.0f64, 5.0, 12.0, 30.0] {
            for e in [-0.2, -0.1, 0.0, 0.1, 0.2] {
                scattered.push((n * f64::exp(e), a * n.powf(-b)));
            }
        }
        let f = fit_power_law(&scattered).unwrap();
        assert!(
            (f.b - b).abs() < 0.02 && (f.a / a - 1.0).abs() < 0.05,
            "{f:?}"
        );
        let r2 = f.r_squared.unwrap();
        assert!(r2 > 0.8 && r2 < 1.0, "{r2}");
    }

    #[test]
    fn too_few_or_invalid_points_give_no_fit() {
        assert_eq!(fit_power_law(&[]), None);
        assert_eq!(fit_power_law(&[(3.0, 0.2)]), None);
        assert_eq!(fit_power_law(&[(3.0, 0.2), (3.0, 0.3)]), None);
        assert_eq!(
            fit_power_law(&[(3.0, 0.2), (f64::NAN, 0.3), (-1.0, 0.1), (0.0, 0.1)]),
            None
        );
        let f = fit_power_law(&[(3.0, 0.2), (9.0, 0.2)]).unwrap();
        assert_eq!(f.r_squared, None);
        assert!(f.b.abs() < 1e-12);
    }

    #[test]
    fn the_scatter_is_reported_per_csr() {
        let s = scatter_by_csr(&[
            (0.2, Some(4.0)),
            (0.1, Some(20.0)),
            (0.2, Some(6.0)),
            (0.1, None),
            (0.2, Some(5.0)),
        ]);
        assert_eq!(s.len(), 2);
        assert_eq!((s[0].csr, s[0].runs, s[0].liquefied), (0.2, 3, 3));
        assert_eq!(s[0].mean, Some(5.0));
        assert!((s[0].std_dev.unwrap() - 1.0).abs() < 1e-12);
        assert_eq!((s[0].min, s[0].max), (Some(4.0), Some(6.0)));
        assert_eq!((s[1].runs, s[1].liquefied, s[1].std_dev), (2, 1, None));
    }
}
