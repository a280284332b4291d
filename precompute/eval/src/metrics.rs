//! The error figures the project reports about itself (ARCHITECTURE.md "Numbers the project reports
//! about itself"): the relative nodal L2 error ‖u − u_truth‖ / ‖u_truth‖, the worst node's
//! error, and the small helpers every report uses (mean and largest nodal displacement,
//! nearest-rank quantiles).

/// Relative L2 error of a displacement field (or of a whole trajectory, field after field)
/// against the truth, accumulated node by node.
///
/// `‖u − u_truth‖² = Σ_i |u_i − t_i|²` and `‖u_truth‖² = Σ_i |t_i|²` are summed in the order
/// the nodes are added, each truth component squared and added on its own, so a trajectory
/// scored step by step and the same values scored at once give the same bits. A node whose
/// value is not finite counts in [`Self::non_finite`] and is left out of the numerator and
/// of the worst node, not of the denominator: the error of the rest stays measurable.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RelativeL2 {
    num: f64,
    den: f64,
    worst: f64,
    non_finite: usize,
}

impl RelativeL2 {
    /// Nothing added yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds nodes: `u` and `truth` hold 3 values per node, in the same order.
    ///
    /// # Panics
    /// If the lengths differ.
    pub fn add(&mut self, u: &[f64], truth: &[f64]) {
        self.add_error(u, truth);
        self.add_truth(truth);
    }

    /// Adds the numerator's part of `add` alone (for a caller that sums ‖u_truth‖² itself).
    pub(crate) fn add_error(&mut self, u: &[f64], truth: &[f64]) {
        assert_eq!(u.len(), truth.len(), "field lengths");
        for (a, b) in u.chunks_exact(3).zip(truth.chunks_exact(3)) {
            if !a.iter().all(|x| x.is_finite()) {
                self.non_finite += 1;
                continue;
            }
            let e2: f64 = (0..3).map(|k| (a[k] - b[k]).powi(2)).sum();
            self.num += e2;
            self.worst = self.worst.max(e2.sqrt());
        }
    }

    /// Adds the denominator's part of `add` alone.
    pub(crate) fn add_truth(&mut self, truth: &[f64]) {
        for x in truth {
            self.den += x * x;
        }
    }

    /// ‖u − u_truth‖ / ‖u_truth‖ over everything added; the absolute error ‖u − u_truth‖
    /// when the truth is zero.
    pub fn relative(&self) -> f64 {
        relative_l2(self.num, self.den)
    }

    /// The worst node's error |u_i − t_i| (absolute, mesh units).
    pub fn worst(&self) -> f64 {
        self.worst
    }

    /// Nodes left out for a non-finite value.
    pub fn non_finite(&self) -> usize {
        self.non_finite
    }
}

/// √(num / den) from the squared norms of an error and of its reference; √num when the
/// reference is zero (the absolute error).
pub fn relative_l2(num: f64, den: f64) -> f64 {
    if den > 0.0 {
        (num / den).sqrt()
    } else {
        num.sqrt()
    }
}

/// The largest nodal displacement magnitude of a 3N vector.
pub fn max_displacement(u: &[f64]) -> f64 {
    u.chunks_exact(3)
        .map(|c| (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt())
        .fold(0.0, f64::max)
}

/// The mean displacement over a set of nodes of a 3N vector.
pub fn mean_displacement(u: &[f64], nodes: &[usize]) -> [f64; 3] {
    let mut m = [0.0; 3];
    for &i in nodes {
        for k in 0..3 {
            m[k] += u[3 * i + k];
        }
    }
    m.map(|x| x / nodes.len().max(1) as f64)
}

/// The q-quantile (nearest rank) of values sorted ascending; NaN for none.
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        n => sorted[((n - 1) as f64 * q.clamp(0.0, 1.0)).round() as usize],
    }
}

/// The median of wall times in seconds, in milliseconds.
pub fn median_ms(seconds: &[f64]) -> f64 {
    let mut t: Vec<f64> = seconds.iter().map(|s| s * 1e3).collect();
    t.sort_by(f64::total_cmp);
    quantile(&t, 0.5)
}

/// The length of a bounding box's diagonal.
pub fn diagonal([lo, hi]: [[f64; 3]; 2]) -> f64 {
    (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_error_of_a_known_field() {
        let truth = [3.0, 0.0, 4.0, 0.0, 0.0, 0.0];
        let u = [3.0, 0.0, 4.0, 0.0, 0.5, 0.0];
        let mut e = RelativeL2::new();
        e.add(&u, &truth);
        assert_eq!(e.relative(), 0.1);
        assert_eq!(e.worst(), 0.5);
        // Zero truth: the absolute error; a non-finite node is counted and left out.
        let mut z = RelativeL2::new();
        z.add(&[0.0, 2.0, 0.0, f64::NAN, 0.0, 0.0], &[0.0; 6]);
        assert_eq!((z.relative(), z.non_finite()), (2.0, 1));
    }

    #[test]
    fn stepwise_and_whole_trajectories_agree_to_the_bit() {
        let truth: Vec<f64> = (0..30).map(|k| (k as f64 * 0.37).sin()).collect();
        let u: Vec<f64> = truth.iter().map(|x| x * 1.01 + 1e-3).collect();
        let mut whole = RelativeL2::new();
        whole.add(&u, &truth);
        let mut steps = RelativeL2::new();
        for (a, b) in u.chunks(9).zip(truth.chunks(9)) {
            steps.add(a, b);
        }
        assert_eq!(whole, steps);
    }

    #[test]
    fn quantiles_and_helpers() {
        assert!(quantile(&[], 0.5).is_nan());
        assert_eq!(quantile(&[1.0, 2.0, 3.0], 0.5), 2.0);
        assert_eq!(median_ms(&[0.003, 0.001, 0.002]), 2.0);
        assert_eq!(max_displacement(&[3.0, 4.0, 0.0, 1.0, 0.0, 0.0]), 5.0);
        assert_eq!(
            mean_displacement(&[1.0, 0.0, 0.0, 3.0, 2.0, 0.0], &[0, 1]),
            [2.0, 1.0, 0.0]
        );
        assert_eq!(diagonal([[0.0; 3], [1.0, 2.0, 2.0]]), 3.0);
    }
}
