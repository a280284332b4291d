//! The saturating curve every dynamics correction is fitted with:
//!
//! ```text
//! ratio(ρ) − 1 ≈ κ ρ² / (1 + κ ρ² / S)
//! ```
//!
//! quadratic in the amplitude at first (the leading term of a ratio even in ρ) and levelling
//! off at S for large ρ (1/S = 0 where it does not level off; `docs/dynamics.md`). Its
//! reciprocal is linear in 1/ρ², 1/(ratio − 1) = (1/κ)(1/ρ²) + 1/S, so [`fit`] is a
//! weighted line fit.

/// (κ, 1/S) of ratio − 1 ≈ κ ρ² / (1 + κ ρ² / S) by least squares on 1/(ratio − 1) =
/// (1/κ)(1/ρ²) + 1/S, each point weighted by (ratio − 1)² so that the residuals are
/// relative; points with ratio ≤ 1 are left out. (0, 0) when fewer than two points are left
/// or the slope is not positive; 1/S ≥ 0 (no saturation when the fit asks for less).
pub fn fit(ratios: &[(f64, f64)]) -> (f64, f64) {
    let pts: Vec<(f64, f64, f64)> = ratios
        .iter()
        .filter(|&&(rho, r)| rho > 0.0 && r > 1.0 && r.is_finite())
        .map(|&(rho, r)| (1.0 / (rho * rho), 1.0 / (r - 1.0), (r - 1.0) * (r - 1.0)))
        .collect();
    if pts.len() < 2 {
        return (0.0, 0.0);
    }
    let sw: f64 = pts.iter().map(|p| p.2).sum();
    let mx = pts.iter().map(|p| p.2 * p.0).sum::<f64>() / sw;
    let my = pts.iter().map(|p| p.2 * p.1).sum::<f64>() / sw;
    let sxx: f64 = pts.iter().map(|p| p.2 * (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| p.2 * (p.0 - mx) * (p.1 - my)).sum();
    if sxx <= 0.0 {
        return (0.0, 0.0);
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    if !(slope > 0.0 && slope.is_finite()) {
        return (0.0, 0.0);
    }
    let kappa = 1.0 / slope;
    if intercept > 0.0 {
        (kappa, intercept)
    } else {
        // No saturation: refit κ alone through the origin.
        let num: f64 = pts.iter().map(|p| p.2 * p.0 * p.1).sum();
        let den: f64 = pts.iter().map(|p| p.2 * p.0 * p.0).sum();
        (if num > 0.0 { den / num } else { 0.0 }, 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::damping::measure::AMPLITUDES;

    #[test]
    fn fit_recovers_a_saturating_curve() {
        let (kappa, s) = (800.0, 400.0);
        let pts: Vec<(f64, f64)> = AMPLITUDES
            .iter()
            .map(|&rho| (rho, 1.0 + kappa * rho * rho / (1.0 + kappa * rho * rho / s)))
            .collect();
        let (k, inv_s) = fit(&pts);
        assert!((k / kappa - 1.0).abs() < 1e-9, "{k}");
        assert!((inv_s * s - 1.0).abs() < 1e-9, "{inv_s}");
        // Growing without saturation: 1/S = 0 and κ through the origin.
        let pts: Vec<(f64, f64)> = AMPLITUDES
            .iter()
            .map(|&rho| (rho, 1.0 + 5.0 * rho * rho))
            .collect();
        let (k, inv_s) = fit(&pts);
        assert!((k / 5.0 - 1.0).abs() < 1e-9 && inv_s == 0.0, "{k} {inv_s}");
        // Nothing above 1: no extra damping.
        assert_eq!(fit(&[(0.1, 1.0), (0.5, 0.9)]), (0.0, 0.0));
    }
}
