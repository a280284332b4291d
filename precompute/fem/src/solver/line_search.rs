//! Line search for the strong Wolfe conditions on φ(α) = Π(u + α d) (Nocedal & Wright,
//! "Numerical Optimization", 2nd ed., Algorithms 3.5 and 3.6: bracketing, then zoom with
//! safeguarded cubic interpolation):
//!
//! - sufficient decrease φ(α) ≤ φ(0) + c₁ α φ'(0),
//! - curvature |φ'(α)| ≤ c₂ |φ'(0)|.
//!
//! Near a solution the decrease a Newton step predicts, ½ rᵀK⁻¹r, drops below the round-off
//! of Π itself, and the plain test above becomes a coin toss. There the approximate Wolfe
//! test of Hager & Zhang (SIAM J. Optim. 16, 2005, eq. 4.1) takes over: φ(α) ≤ φ(0) + ε_f
//! and φ'(α) ≤ (2c₁ − 1) φ'(0), which follows from the quadratic model and needs only
//! derivatives, which stay accurate. ε_f is the caller's bound on Π's round-off.
//!
//! A trial whose φ is not finite (Neo-Hookean with an inverted element: Ψ = +∞) fails the
//! sufficient-decrease test and shrinks the bracket, so such a step is never accepted.

/// Line-search constants.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Wolfe {
    /// Sufficient-decrease constant c₁.
    pub c1: f64,
    /// Curvature constant c₂ (0.9 is the usual choice for Newton directions).
    pub c2: f64,
    /// Most evaluations of φ per search.
    pub max_evals: usize,
    /// Largest step tried when φ keeps decreasing past α = 1.
    pub alpha_max: f64,
}

impl Default for Wolfe {
    fn default() -> Self {
        Self {
            c1: 1e-4,
            c2: 0.9,
            max_evals: 40,
            alpha_max: 8.0,
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct Point {
    alpha: f64,
    phi: f64,
    dphi: f64,
}

/// Find a step α > 0 along a descent direction (`dphi0 < 0`). `eval(α)` returns
/// `(φ(α), φ'(α))`, with `φ = +∞` where Π is undefined. Returns the accepted α: one meeting
/// the (approximate) strong Wolfe conditions, or, if the evaluations run out first, the best
/// step found that meets sufficient decrease. `None` if not even that exists.
pub(crate) fn strong_wolfe(
    phi0: f64,
    dphi0: f64,
    eps_f: f64,
    params: &Wolfe,
    eval: &mut dyn FnMut(f64) -> (f64, f64),
) -> Option<f64> {
    debug_assert!(dphi0 < 0.0);
    let Wolfe {
        c1,
        c2,
        max_evals,
        alpha_max,
    } = *params;
    let sufficient = |p: &Point| {
        p.phi.is_finite()
            && (p.phi <= phi0 + c1 * p.alpha * dphi0
                || (p.phi <= phi0 + eps_f && p.dphi <= (2.0 * c1 - 1.0) * dphi0))
    };
    let curvature = |p: &Point| p.dphi.abs() <= c2 * dphi0.abs();
    let mut probe = |alpha: f64| {
        let (phi, dphi) = eval(alpha);
        if phi.is_finite() && dphi.is_finite() {
            Point { alpha, phi, dphi }
        } else {
            Point {
                alpha,
                phi: f64::INFINITY,
                dphi: f64::INFINITY,
            }
        }
    };

    let mut evals = 0;
    let mut prev = Point {
        alpha: 0.0,
        phi: phi0,
        dphi: dphi0,
    };
    let mut alpha = 1.0;
    let (lo, hi) = loop {
        let cur = probe(alpha);
        evals += 1;
        if !sufficient(&cur) || (evals > 1 && cur.phi >= prev.phi) {
            break (prev, cur);
        }
        if curvature(&cur) {
            return Some(cur.alpha);
        }
        if cur.dphi >= 0.0 {
            break (cur, prev);
        }
        if alpha >= alpha_max || evals >= max_evals {
            // Still descending at the largest step allowed: it satisfies sufficient decrease.
            return Some(cur.alpha);
        }
        prev = cur;
        alpha = (2.0 * alpha).min(alpha_max);
    };
    zoom(
        lo,
        hi,
        evals,
        max_evals,
        eps_f,
        &sufficient,
        &curvature,
        &mut probe,
    )
}

/// Algorithm 3.6: `lo` satisfies sufficient decrease and has the lowest φ seen; the bracket
/// [lo, hi] contains a step meeting the strong Wolfe conditions.
#[allow(clippy::too_many_arguments)]
fn zoom(
    mut lo: Point,
    mut hi: Point,
    mut evals: usize,
    max_evals: usize,
    eps_f: f64,
    sufficient: &dyn Fn(&Point) -> bool,
    curvature: &dyn Fn(&Point) -> bool,
    probe: &mut dyn FnMut(f64) -> Point,
) -> Option<f64> {
    while evals < max_evals {
        let alpha = interpolate(&lo, &hi);
        let cur = probe(alpha);
        evals += 1;
        // "Not better than lo" allows for Π's round-off, as the sufficient-decrease test does.
        if !sufficient(&cur) || cur.phi > lo.phi + eps_f {
            hi = cur;
        } else {
            if curvature(&cur) {
                return Some(cur.alpha);
            }
            if cur.dphi * (hi.alpha - lo.alpha) >= 0.0 {
                hi = lo;
            }
            lo = cur;
        }
        if (hi.alpha - lo.alpha).abs() <= 1e-12 * hi.alpha.abs().max(lo.alpha.abs()) {
            break;
        }
    }
    (lo.alpha > 0.0).then_some(lo.alpha)
}

/// Minimiser of the cubic through (lo, hi) matching values and slopes (N&W eq. 3.59),
/// kept at least 10 % of the bracket away from either end; bisection when the cubic is not
/// usable (an infinite φ at hi, or no real minimiser).
fn interpolate(lo: &Point, hi: &Point) -> f64 {
    let (a, b) = (lo.alpha.min(hi.alpha), lo.alpha.max(hi.alpha));
    let w = b - a;
    let mid = 0.5 * (a + b);
    if !(hi.phi.is_finite() && hi.dphi.is_finite()) {
        return mid;
    }
    let d1 = lo.dphi + hi.dphi - 3.0 * (lo.phi - hi.phi) / (lo.alpha - hi.alpha);
    let disc = d1 * d1 - lo.dphi * hi.dphi;
    if disc.is_nan() || disc < 0.0 {
        return mid;
    }
    let d2 = (hi.alpha - lo.alpha).signum() * disc.sqrt();
    let denom = hi.dphi - lo.dphi + 2.0 * d2;
    let alpha = hi.alpha - (hi.alpha - lo.alpha) * (hi.dphi + d2 - d1) / denom;
    if alpha.is_finite() {
        alpha.clamp(a + 0.1 * w, b - 0.1 * w)
    } else {
        mid
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On a quadratic the Newton step α = 1 is exact and accepted at once.
    #[test]
    fn quadratic_accepts_unit_step() {
        let mut n = 0;
        let a = strong_wolfe(0.0, -2.0, 0.0, &Wolfe::default(), &mut |a| {
            n += 1;
            (a * a - 2.0 * a, 2.0 * a - 2.0)
        });
        assert_eq!(a, Some(1.0));
        assert_eq!(n, 1);
    }

    /// φ undefined beyond α = 0.3 (an inverted element): the step must shrink below it and
    /// still meet the Wolfe conditions of the remaining function.
    #[test]
    fn infinite_trials_shrink_the_step() {
        let params = Wolfe::default();
        // φ(α) = −ln(0.3 − α) − 10α: minimum at α = 0.2, +∞ for α ≥ 0.3.
        let f = |a: f64| {
            if a >= 0.3 {
                (f64::INFINITY, f64::INFINITY)
            } else {
                (-(0.3 - a).ln() - 10.0 * a, 1.0 / (0.3 - a) - 10.0)
            }
        };
        let (phi0, dphi0) = f(0.0);
        let a = strong_wolfe(phi0, dphi0, 0.0, &params, &mut |a| f(a)).unwrap();
        assert!(a > 0.0 && a < 0.3);
        let (phi, dphi) = f(a);
        assert!(phi <= phi0 + params.c1 * a * dphi0);
        assert!(dphi.abs() <= params.c2 * dphi0.abs());
    }

    /// A step far too short (φ keeps decreasing) is expanded.
    #[test]
    fn short_direction_is_expanded() {
        // φ(α) = (α − 50)²: at α = 1 the slope is still 98 % of the initial one.
        let a = strong_wolfe(2500.0, -100.0, 0.0, &Wolfe::default(), &mut |a| {
            ((a - 50.0).powi(2), 2.0 * (a - 50.0))
        })
        .unwrap();
        assert_eq!(a, 8.0, "expanded up to alpha_max");
    }

    /// An ascent everywhere (no decrease at any step) is reported as failure.
    #[test]
    fn undefined_everywhere_fails() {
        let a = strong_wolfe(0.0, -1.0, 0.0, &Wolfe::default(), &mut |_| {
            (f64::INFINITY, 0.0)
        });
        assert_eq!(a, None);
    }
}
