//! The checker behind `deepwarp stress`: what "stable" means for the runtime's modal step
//! `q̈ + C_r q̇ + Λ q = f`, measured from the state and output of every step.
//!
//! **Energy.** The runtime's per-mode Newmark average acceleration (β = ¼, γ = ½) satisfies,
//! for each step n → n+1 with f̂ = q̈ + c q̇ + λ q (the modal force the step ended on, read
//! back from the state), the discrete energy balance
//!
//! ```text
//! E_{n+1} − E_n = ½ (f̂_n + f̂_{n+1})·(q_{n+1} − q_n) − (h/4) Σ_j c_j (q̇_n + q̇_{n+1})_j²,
//! E = ½ q̇ᵀq̇ + ½ qᵀΛq
//! ```
//!
//! (from q₁ − q₀ = h/2 (q̇₀ + q̇₁) and q̇₁ − q̇₀ = h/2 (q̈₀ + q̈₁)). Two measures follow:
//!
//! - [`EnergyMeasure::Equilibrium`], for a load whose modal force f is constant (no
//!   stiffness warping): the energy about the static equilibrium q* = Λ⁻¹ f,
//!   `E* = ½ q̇ᵀq̇ + ½ (q − q*)ᵀΛ(q − q*)`, is conserved when C = 0 and never grows when C ≥ 0.
//!   The **energy drift** is `(max_{n≥1} E*_n − E*_1) / E*_1`: the relative change of the
//!   modal energy for an undamped free vibration, 0 for a damped one (E* only decays), and
//!   positive beyond round-off only if the step creates energy. The reference is the state
//!   after the first step because a run from rest starts with q̈ = 0, i.e. f_0 = 0: the
//!   scheme ramps the load over the first step, and only from then on is f constant. Because
//!   `|q_j − q*_j| ≤ √(2 E*/λ_j)`, a bounded E* bounds every displacement.
//! - [`EnergyMeasure::Balance`], when the force changes with the state (warping rotates each
//!   node's force): the **energy drift** is the largest residual of the balance above summed
//!   over the run, `max_n |E_n − E_0 − W_n + D_n| / max_n E_n`, W the load's work and D the
//!   damping's dissipation as the scheme accounts them.
//!
//! Both are computed in f64 from the f32 state, whose rounding makes them a random walk of
//! ≈ ε_f32 √n (6e-5 after 10⁶ steps); [`Tolerances::energy`] = 1e-3 leaves room for that and
//! nothing more.
//!
//! **Growth.** Besides the energy, a case fails if any state or output value is not finite,
//! if a step is refused, or — where the growth check applies — if the measured energy's
//! maximum over the last quarter of the run exceeds its maximum over steps 1 to ¾N by more
//! than the energy tolerance (something still growing at the end). The check applies to the
//! equilibrium measure always (E* never grows); to the balance measure only when the caller
//! says the run outlasts the transient (a damped body loaded from rest gains energy until it
//! settles, which is not growth), see [`Monitor::new`].
//!
//! **Correction.** With a network, each output frame's correction δu = u − base (ũ, or
//! modal warping's W_MW(w) ũ for a network of that base) is compared
//! with the guard's bound ρ B u_max (unit-sphere radius × the network's output bound × its training max |ũ|, see `Net::correction_bound`): the guard
//! must hold for any load. The reported ratio is `max_i |δu_i| / max_i |base_i|` per frame, the
//! largest over the run (frames with ũ = 0 are left out of the ratio).

/// How much the checks allow.
#[derive(Debug, Clone, Copy)]
pub struct Tolerances {
    /// Energy drift and late/early energy growth allowed (relative).
    pub energy: f64,
    /// Relative slack on the guard's bound |δu| ≤ ρB (f32 round-off of ρ Qᵀ δ).
    pub guard: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Self {
            energy: 1e-3,
            guard: 1e-4,
        }
    }
}

/// Which energy the run is judged by (see the module doc).
#[derive(Debug, Clone, PartialEq)]
pub enum EnergyMeasure {
    /// Constant modal force f (length r): E* about q* = Λ⁻¹ f.
    Equilibrium(Vec<f64>),
    /// State-dependent force: the discrete energy balance.
    Balance,
}

impl EnergyMeasure {
    /// Its name in reports.
    pub fn name(&self) -> &'static str {
        match self {
            EnergyMeasure::Equilibrium(_) => "equilibrium",
            EnergyMeasure::Balance => "balance",
        }
    }
}

/// The result of one case.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseReport {
    /// Steps completed.
    pub steps: usize,
    /// Largest finite |u| of an output node over the run (mesh units).
    pub max_u: f64,
    /// Non-finite values seen in the state and the outputs.
    pub nan_count: usize,
    /// The energy drift of the measure (see the module doc); `None` if not finite.
    pub energy_drift: Option<f64>,
    /// The measure's name.
    pub energy_measure: &'static str,
    /// The balance residual (always computed), relative to the largest modal energy.
    pub energy_balance_error: Option<f64>,
    /// max of the measured energy over the last quarter / over steps 1 to ¾N.
    pub late_energy_ratio: Option<f64>,
    /// Whether `late_energy_ratio` was checked.
    pub growth_checked: bool,
    /// `max_i |δu_i| / max_i |ũ_i|` of the last corrected frame (ũ ≠ 0).
    pub final_correction_ratio: Option<f64>,
    /// Largest `max_i |δu_i| / max_i |ũ_i|` over frames with ũ ≠ 0 (with a network).
    pub max_correction_ratio: Option<f64>,
    /// Largest |δu_i| (with a network).
    pub max_correction: Option<f64>,
    /// Output-node corrections that exceeded the guard's bound.
    pub guard_violations: usize,
    /// Why the case failed; empty if it passed.
    pub failures: Vec<String>,
}

impl CaseReport {
    /// Whether every check passed.
    pub fn passed(&self) -> bool {
        self.failures.is_empty()
    }
}

/// Follows one run step by step and judges it.
#[derive(Debug, Clone)]
pub struct Monitor {
    lambda: Vec<f64>,
    c: Vec<f64>,
    h: f64,
    measure: EnergyMeasure,
    q_star: Vec<f64>,
    tol: Tolerances,
    total_steps: usize,
    guard_bound: Option<f64>,
    check_growth: bool,
    check_drift: bool,
    last_ratio: Option<f64>,
    // Previous state (f64 copies), its modal masses and its force f̂.
    q: Vec<f64>,
    v: Vec<f64>,
    mu: Vec<f64>,
    f: Vec<f64>,
    e0: f64,
    m0: f64,
    m1: f64,
    work: f64,
    dissipation: f64,
    max_balance: f64,
    max_energy: f64,
    max_measure_after_start: f64,
    max_early: f64,
    max_late: f64,
    nan_count: usize,
    max_u: f64,
    max_ratio: Option<f64>,
    max_correction: Option<f64>,
    guard_violations: usize,
    worst_guard: f64,
    steps: usize,
    step_error: Option<String>,
}

fn widen(x: &[f32]) -> Vec<f64> {
    x.iter().map(|&v| f64::from(v)).collect()
}

impl Monitor {
    /// A monitor for modes with eigenvalues `lambda` and damping `damping` stepped with `dt`,
    /// starting from the state (q, q̇, q̈), over `total_steps` steps. `guard_bound` is ρB for
    /// an asset with a network. `settles`: whether the run is long enough to settle (e.g.
    /// ten energy e-folding times 1/min_j c_j), which turns on the growth check for the
    /// balance measure.
    ///
    /// # Panics
    /// If the slices' lengths differ.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        lambda: &[f32],
        damping: &[f32],
        dt: f64,
        state: (&[f32], &[f32], &[f32]),
        measure: EnergyMeasure,
        total_steps: usize,
        guard_bound: Option<f64>,
        settles: bool,
        tol: Tolerances,
    ) -> Self {
        let r = lambda.len();
        assert!(damping.len() == r && state.0.len() == r && state.1.len() == r);
        assert!(state.2.len() == r);
        let lambda = widen(lambda);
        let c = widen(damping);
        let q_star = match &measure {
            EnergyMeasure::Equilibrium(f) => {
                assert_eq!(f.len(), r);
                f.iter()
                    .zip(&lambda)
                    .map(|(&f, &l)| if l > 0.0 { f / l } else { 0.0 })
                    .collect()
            }
            EnergyMeasure::Balance => vec![0.0; r],
        };
        let check_growth = settles || matches!(measure, EnergyMeasure::Equilibrium(_));
        let mut m = Self {
            lambda,
            c,
            h: dt,
            measure,
            q_star,
            tol,
            total_steps: total_steps.max(1),
            guard_bound,
            check_growth,
            check_drift: true,
            last_ratio: None,
            q: Vec::new(),
            v: Vec::new(),
            mu: vec![1.0; r],
            f: Vec::new(),
            e0: 0.0,
            m0: 0.0,
            m1: 0.0,
            work: 0.0,
            dissipation: 0.0,
            max_balance: 0.0,
            max_energy: 0.0,
            max_measure_after_start: f64::NEG_INFINITY,
            max_early: 0.0,
            max_late: 0.0,
            nan_count: 0,
            max_u: 0.0,
            max_ratio: None,
            max_correction: None,
            guard_violations: 0,
            worst_guard: 0.0,
            steps: 0,
            step_error: None,
        };
        m.nan_count += Self::non_finite(state);
        let (q, v, a) = (widen(state.0), widen(state.1), widen(state.2));
        let mu = vec![1.0; r];
        m.f = m.force(&q, &v, &a, &mu);
        m.e0 = m.energy(&q, &v, &mu);
        m.m0 = m.measured(&q, &v, &mu);
        m.max_energy = m.e0;
        m.q = q;
        m.v = v;
        m
    }

    /// Reports the energy drift without failing on it, for a run whose energy is not meant
    /// to be conserved (the whirl correction's undamped whirl); the growth check stays.
    pub fn without_drift_check(mut self) -> Self {
        self.check_drift = false;
        self
    }

    fn non_finite(state: (&[f32], &[f32], &[f32])) -> usize {
        state
            .0
            .iter()
            .chain(state.1)
            .chain(state.2)
            .filter(|x| !x.is_finite())
            .count()
    }

    fn force(&self, q: &[f64], v: &[f64], a: &[f64], mu: &[f64]) -> Vec<f64> {
        (0..q.len())
            .map(|j| mu[j] * a[j] + self.c[j] * v[j] + self.lambda[j] * q[j])
            .collect()
    }

    fn energy(&self, q: &[f64], v: &[f64], mu: &[f64]) -> f64 {
        (0..q.len())
            .map(|j| 0.5 * mu[j] * v[j] * v[j] + 0.5 * self.lambda[j] * q[j] * q[j])
            .sum()
    }

    fn measured(&self, q: &[f64], v: &[f64], mu: &[f64]) -> f64 {
        match self.measure {
            EnergyMeasure::Balance => self.energy(q, v, mu),
            EnergyMeasure::Equilibrium(_) => (0..q.len())
                .map(|j| {
                    let d = q[j] - self.q_star[j];
                    0.5 * mu[j] * v[j] * v[j] + 0.5 * self.lambda[j] * d * d
                })
                .sum(),
        }
    }

    /// Records a refused step: the case fails, and the run should stop.
    pub fn step_failed(&mut self, message: impl Into<String>) {
        if self.step_error.is_none() {
            self.step_error = Some(format!(
                "step {} refused: {}",
                self.steps + 1,
                message.into()
            ));
        }
    }

    /// Records the state (q, q̇, q̈) after one completed step.
    ///
    /// # Panics
    /// If a slice's length is not r.
    pub fn record_state(&mut self, q: &[f32], v: &[f32], a: &[f32]) {
        let ones = vec![1.0; self.lambda.len()];
        self.record_state_with_masses(q, v, a, &ones);
    }

    /// [`Monitor::record_state`] for a step with modal masses `mu` (the runtime's period
    /// correction, `State::modal_masses`): f̂ = μ q̈ + c q̇ + λ q and E = ½ μ q̇² + ½ λ q². A
    /// step whose μ differs from the previous one's starts from q̇ scaled by √(μ_old / μ_new)
    /// (the runtime's rescaling, which keeps ½ μ q̇² and f̂), so the step's damping acts on
    /// that q̇.
    ///
    /// # Panics
    /// If a slice's length is not r.
    pub fn record_state_with_masses(&mut self, q: &[f32], v: &[f32], a: &[f32], mu: &[f32]) {
        let r = self.lambda.len();
        assert!(q.len() == r && v.len() == r && a.len() == r && mu.len() == r);
        self.steps += 1;
        let bad = Self::non_finite((q, v, a));
        self.nan_count += bad;
        if bad > 0 {
            return;
        }
        let (q, v, a, mu) = (widen(q), widen(v), widen(a), widen(mu));
        let f = self.force(&q, &v, &a, &mu);
        let mut w = 0.0;
        let mut d = 0.0;
        for j in 0..r {
            w += 0.5 * (self.f[j] + f[j]) * (q[j] - self.q[j]);
            let s = self.v[j] * (self.mu[j] / mu[j]).sqrt() + v[j];
            d += 0.25 * self.h * self.c[j] * s * s;
        }
        self.work += w;
        self.dissipation += d;
        let e = self.energy(&q, &v, &mu);
        self.max_energy = self.max_energy.max(e);
        let residual = e - self.e0 - self.work + self.dissipation;
        self.max_balance = self.max_balance.max(residual.abs());
        let m = self.measured(&q, &v, &mu);
        if self.steps == 1 {
            self.m1 = m;
        }
        self.max_measure_after_start = self.max_measure_after_start.max(m);
        // Early: steps 1 ..= ⌈3N/4⌉ − 1 (after the first step's load ramp, as the drift);
        // late: the rest. Runs under 4 steps have no late window.
        if self.total_steps < 4 || 4 * self.steps < 3 * self.total_steps {
            self.max_early = self.max_early.max(m);
        } else {
            self.max_late = self.max_late.max(m);
        }
        (self.q, self.v, self.mu, self.f) = (q, v, mu, f);
    }

    /// Records one output frame `u` (3 per output node); with a network, `base` holds what
    /// its correction was added to at the same nodes (ũ, or W_MW(w) ũ for a modal-warping
    /// base: `Model::correction_base`) so that δu = u − base is checked against the guard.
    ///
    /// # Panics
    /// If `base` is given with a different length.
    pub fn record_output(&mut self, u: &[f32], base: Option<&[f32]>) {
        self.nan_count += u.iter().filter(|x| !x.is_finite()).count();
        for c in u.chunks_exact(3) {
            let m = norm(c);
            if m.is_finite() {
                self.max_u = self.max_u.max(m);
            }
        }
        let Some(lin) = base else {
            return;
        };
        assert_eq!(lin.len(), u.len());
        self.nan_count += lin.iter().filter(|x| !x.is_finite()).count();
        let (mut max_du, mut max_lin) = (0.0f64, 0.0f64);
        for (uc, lc) in u.chunks_exact(3).zip(lin.chunks_exact(3)) {
            let du = [
                f64::from(uc[0]) - f64::from(lc[0]),
                f64::from(uc[1]) - f64::from(lc[1]),
                f64::from(uc[2]) - f64::from(lc[2]),
            ];
            let m = (du[0] * du[0] + du[1] * du[1] + du[2] * du[2]).sqrt();
            if !m.is_finite() {
                continue;
            }
            max_du = max_du.max(m);
            max_lin = max_lin.max(norm(lc));
            if let Some(b) = self.guard_bound
                && m > b * (1.0 + self.tol.guard)
            {
                self.guard_violations += 1;
                self.worst_guard = self.worst_guard.max(m);
            }
        }
        self.max_correction = Some(self.max_correction.unwrap_or(0.0).max(max_du));
        if max_lin > 0.0 {
            let ratio = max_du / max_lin;
            self.last_ratio = Some(ratio);
            self.max_ratio = Some(self.max_ratio.unwrap_or(0.0).max(ratio));
        }
    }

    /// The verdict.
    pub fn finish(self) -> CaseReport {
        let tol = self.tol.energy;
        let drift = match self.measure {
            EnergyMeasure::Equilibrium(_) => {
                if self.steps == 0 {
                    0.0
                } else if self.m1 > 0.0 {
                    (self.max_measure_after_start - self.m1) / self.m1
                } else if self.max_measure_after_start <= 0.0 {
                    0.0
                } else {
                    f64::INFINITY
                }
            }
            EnergyMeasure::Balance => ratio_or_zero(self.max_balance, self.max_energy),
        };
        let balance = ratio_or_zero(self.max_balance, self.max_energy);
        let late = if self.steps == 0 {
            0.0
        } else {
            ratio_or_zero(self.max_late, self.max_early)
        };
        let mut failures = Vec::new();
        if let Some(e) = &self.step_error {
            failures.push(e.clone());
        }
        if self.nan_count > 0 {
            failures.push(format!("{} non-finite values", self.nan_count));
        }
        if self.check_drift && (drift.is_nan() || drift > tol) {
            failures.push(format!(
                "energy drift {drift:.3e} above {tol:.0e} ({} measure)",
                self.measure.name()
            ));
        }
        if self.check_growth && (late.is_nan() || late > 1.0 + tol) {
            failures.push(format!(
                "energy still growing: last-quarter maximum {late:.6} x the earlier maximum"
            ));
        }
        if self.guard_violations > 0 {
            failures.push(format!(
                "guard: {} corrections above the guard bound {:.3e} (largest {:.3e})",
                self.guard_violations,
                self.guard_bound.unwrap_or(0.0),
                self.worst_guard
            ));
        }
        let finite = |x: f64| x.is_finite().then_some(x);
        CaseReport {
            steps: self.steps,
            max_u: self.max_u,
            nan_count: self.nan_count,
            energy_drift: finite(drift),
            energy_measure: self.measure.name(),
            energy_balance_error: finite(balance),
            late_energy_ratio: finite(late),
            growth_checked: self.check_growth,
            final_correction_ratio: self.last_ratio,
            max_correction_ratio: self.max_ratio,
            max_correction: self.max_correction,
            guard_violations: self.guard_violations,
            failures,
        }
    }
}

fn norm(c: &[f32]) -> f64 {
    c.iter()
        .map(|&x| f64::from(x) * f64::from(x))
        .sum::<f64>()
        .sqrt()
}

/// a / b, 0 when both are 0, +∞ when only b is.
fn ratio_or_zero(a: f64, b: f64) -> f64 {
    if b > 0.0 {
        a / b
    } else if a > 0.0 {
        f64::INFINITY
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The runtime's closed-form Newmark step in f64 (an independent copy of the textbook
    /// update: predict, solve for q̈, correct), narrowed to f32 as the runtime stores it.
    fn newmark(s: (f32, f32, f32), l: f64, c: f64, f: f64, h: f64) -> (f32, f32, f32) {
        let (q0, v0, a0) = (f64::from(s.0), f64::from(s.1), f64::from(s.2));
        let qp = q0 + h * v0 + 0.25 * h * h * a0;
        let vp = v0 + 0.5 * h * a0;
        let a1 = (f - c * vp - l * qp) / (1.0 + 0.5 * h * c + 0.25 * h * h * l);
        (
            (qp + 0.25 * h * h * a1) as f32,
            (vp + 0.5 * h * a1) as f32,
            a1 as f32,
        )
    }

    /// Runs two modes under a constant force with `inject` applied to the state after each
    /// step (a deliberately broken integrator when it does anything).
    fn run(
        c: [f32; 2],
        f: [f64; 2],
        steps: usize,
        measure: EnergyMeasure,
        inject: impl Fn(usize, &mut [(f32, f32, f32); 2]),
    ) -> CaseReport {
        let lambda = [4.0f32, 2500.0];
        let h = 0.05;
        let zero = [0.0f32; 2];
        let mut m = Monitor::new(
            &lambda,
            &c,
            h,
            (&zero, &zero, &zero),
            measure,
            steps,
            None,
            true,
            Tolerances::default(),
        );
        let mut s = [(0.0f32, 0.0f32, 0.0f32); 2];
        for n in 0..steps {
            for j in 0..2 {
                s[j] = newmark(s[j], f64::from(lambda[j]), f64::from(c[j]), f[j], h);
            }
            inject(n, &mut s);
            m.record_state(&[s[0].0, s[1].0], &[s[0].1, s[1].1], &[s[0].2, s[1].2]);
            m.record_output(&[s[0].0, s[1].0, 0.0], None);
        }
        m.finish()
    }

    /// One damped mode whose modal mass switches between 1 and 3 every 37 steps under a
    /// force that changes with it, stepped as the runtime's period correction steps it (q̇
    /// scaled by √(μ_old / μ_new), q̈ so that μ q̈ + c q̇ carries over, then Newmark with λ/μ,
    /// c/μ, f/μ): the balance holds when the monitor is given the masses, and fails when it
    /// is told they are 1.
    #[test]
    fn the_balance_counts_the_modal_masses() {
        let (lambda, c, h) = (4.0f32, 0.2f64, 0.05);
        let steps = 2000;
        let report = |with_masses: bool| {
            let zero = [0.0f32];
            let mut m = Monitor::new(
                &[lambda],
                &[c as f32],
                h,
                (&zero, &zero, &zero),
                EnergyMeasure::Balance,
                steps,
                None,
                false,
                Tolerances::default(),
            );
            let (mut s, mut mu0) = ((0.0f32, 0.0f32, 0.0f32), 1.0f64);
            for n in 0..steps {
                let (mu, f) = if (n / 37) % 2 == 0 {
                    (1.0, -2.0)
                } else {
                    (3.0, -2.5)
                };
                let (v0, a0) = (f64::from(s.1), f64::from(s.2));
                let v1 = v0 * (mu0 / mu).sqrt();
                let a1 = (mu0 * a0 + c * (v0 - v1)) / mu;
                let start = (s.0, v1 as f32, a1 as f32);
                s = newmark(start, f64::from(lambda) / mu, c / mu, f / mu, h);
                let masses = [if with_masses { mu as f32 } else { 1.0 }];
                m.record_state_with_masses(&[s.0], &[s.1], &[s.2], &masses);
                mu0 = mu;
            }
            m.finish()
        };
        let right = report(true);
        assert!(right.passed(), "{:?}", right.failures);
        assert!(
            right.energy_drift.unwrap() < 1e-5,
            "{:?}",
            right.energy_drift
        );
        let wrong = report(false);
        assert!(!wrong.passed(), "{:?}", wrong.energy_drift);
    }

    #[test]
    fn an_exact_newmark_run_passes_both_measures() {
        let f = [1.0, -3.0];
        for measure in [
            EnergyMeasure::Equilibrium(f.to_vec()),
            EnergyMeasure::Balance,
        ] {
            for c in [[0.0f32, 0.0], [0.3, 2.0]] {
                let r = run(c, f, 20_000, measure.clone(), |_, _| {});
                assert!(r.passed(), "{measure:?} c {c:?}: {:?}", r.failures);
                let drift = r.energy_drift.unwrap();
                if c[0] == 0.0 {
                    assert!(drift.abs() < 1e-5, "undamped drift {drift}");
                } else if matches!(measure, EnergyMeasure::Equilibrium(_)) {
                    // Damped: E* only decays after the first step, so nothing exceeds E*_1.
                    assert!(drift.abs() < 1e-12, "damped drift {drift}");
                }
                assert!(r.energy_balance_error.unwrap() < 1e-5);
            }
        }
    }

    #[test]
    fn an_injected_nan_is_counted_and_fails() {
        let r = run(
            [0.0, 0.0],
            [1.0, 0.0],
            100,
            EnergyMeasure::Balance,
            |n, s| {
                if n == 50 {
                    s[1].1 = f32::NAN;
                }
            },
        );
        assert!(!r.passed());
        assert!(r.nan_count >= 1, "{r:?}");
        assert!(r.failures.iter().any(|f| f.contains("non-finite")));
    }

    #[test]
    fn injected_energy_growth_fails_both_measures() {
        // 0.1 % more velocity each step: an amplification factor a correct step never has.
        for measure in [
            EnergyMeasure::Equilibrium(vec![1.0, 0.0]),
            EnergyMeasure::Balance,
        ] {
            let r = run([0.0, 0.0], [1.0, 0.0], 2000, measure.clone(), |_, s| {
                s[0].1 *= 1.001;
            });
            assert!(!r.passed(), "{measure:?}");
            assert!(r.energy_drift.is_none_or(|d| d > 1e-3), "{r:?}");
            assert!(r.late_energy_ratio.is_none_or(|x| x > 1.001), "{r:?}");
        }
    }

    #[test]
    fn zero_load_from_rest_must_stay_at_rest() {
        let r = run(
            [0.0, 0.0],
            [0.0, 0.0],
            10,
            EnergyMeasure::Equilibrium(vec![0.0; 2]),
            |_, _| {},
        );
        assert!(r.passed());
        assert_eq!((r.energy_drift, r.max_u), (Some(0.0), 0.0));
        let r = run(
            [0.0, 0.0],
            [0.0, 0.0],
            10,
            EnergyMeasure::Equilibrium(vec![0.0; 2]),
            |n, s| {
                if n == 3 {
                    s[0].0 = 1e-3;
                }
            },
        );
        assert!(!r.passed(), "energy from nothing must fail");
    }

    #[test]
    fn the_guard_bound_is_enforced_and_the_ratio_reported() {
        let z = [0.0f32; 1];
        let mut m = Monitor::new(
            &[1.0],
            &[0.0],
            0.1,
            (&z, &z, &z),
            EnergyMeasure::Balance,
            1,
            Some(0.5),
            true,
            Tolerances::default(),
        );
        m.record_state(&z, &z, &z);
        m.record_output(
            &[2.0, 0.0, 0.0, 1.4, 0.0, 0.0],
            Some(&[2.0, 0.0, 0.0, 1.0, 0.0, 0.0]),
        );
        let r = m.finish();
        assert!(r.passed(), "{:?}", r.failures);
        assert!((r.max_correction_ratio.unwrap() - 0.2).abs() < 1e-6);
        let mut m = Monitor::new(
            &[1.0],
            &[0.0],
            0.1,
            (&z, &z, &z),
            EnergyMeasure::Balance,
            1,
            Some(0.5),
            true,
            Tolerances::default(),
        );
        m.record_output(&[0.6, 0.0, 0.0], Some(&[0.0, 0.0, 0.0]));
        let r = m.finish();
        assert_eq!(r.guard_violations, 1);
        assert!(!r.passed());
        assert_eq!(r.max_correction_ratio, None);
    }
}
