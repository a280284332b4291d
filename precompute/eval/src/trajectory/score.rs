//! One method's trajectory scored against the truth as it runs, and the finished result.

use super::setup::Setup;
use crate::metrics::{RelativeL2, mean_displacement, median_ms, relative_l2};

/// Accumulates one method's errors step by step.
pub(crate) struct Score<'t> {
    truth: &'t [Vec<f64>],
    probe: &'t [usize],
    nodes: RelativeL2,
    probe_num: f64,
    probe_path: Vec<[f64; 3]>,
    times: Vec<f64>,
    frames: Vec<Vec<f64>>,
    frame_every: Option<usize>,
}

impl<'t> Score<'t> {
    pub fn new(truth: &'t [Vec<f64>], probe: &'t [usize], frame_every: Option<usize>) -> Self {
        Self {
            truth,
            probe,
            nodes: RelativeL2::new(),
            probe_num: 0.0,
            probe_path: Vec::with_capacity(truth.len()),
            times: Vec::with_capacity(truth.len()),
            frames: Vec::new(),
            frame_every,
        }
    }

    /// Step n's output-node displacements (3 per output node) and its wall time.
    pub fn record(&mut self, n: usize, u: &[f64], seconds: f64) {
        let t = &self.truth[n];
        self.nodes.add(u, t);
        let p = mean_displacement(u, self.probe);
        let pt = mean_displacement(t, self.probe);
        self.probe_num += (0..3).map(|k| (p[k] - pt[k]).powi(2)).sum::<f64>();
        self.probe_path.push(p);
        self.times.push(seconds);
        if self.frame_every.is_some_and(|k| (n + 1).is_multiple_of(k)) {
            self.frames.push(u.to_vec());
        }
    }
}

/// A finished method.
#[derive(Debug, Clone)]
pub struct MethodResult {
    /// The method (`truth`, `linear`, `linear_modal`, `modal_warping`, `rotation_strain`,
    /// `warped_linear`, `deepwarp`, and the `_uncorrected`, `_no_KEY`, `_damping_scaled` and
    /// `_damping_matched` runs).
    pub name: String,
    /// Modes r (`None`: the full space).
    pub modes: Option<usize>,
    /// Network weights (`f32`, `i16`, `i8`) of a DeepWarp run.
    pub quant: Option<&'static str>,
    /// Storage of Φ (`f32`, `f16`, `i16`) of a run on the runtime; `None` in the full space.
    pub phi: Option<&'static str>,
    /// ‖U − U_truth‖ / ‖U_truth‖ stacking every step and output node.
    pub relative_error: f64,
    /// The worst node's error at any step over the bounding-box diagonal.
    pub max_node_error: f64,
    /// The relative error of the probe's mean displacement over time.
    pub probe_error: f64,
    /// Median wall time of one step.
    pub ms_per_step: f64,
    /// Node values that were not finite (left out of the errors).
    pub non_finite: usize,
    /// The probe's mean displacement after every step.
    pub probe_path: Vec<[f64; 3]>,
    /// Output-node displacements every K steps (with frames asked for).
    pub frames: Vec<Vec<f64>>,
    /// The factor on the scene's Rayleigh coefficients this run used (1 unless calibrated).
    pub damping_scale: f64,
    /// The probe's logarithmic decrement per cycle, measured as the truth's is.
    pub log_decrement: Option<f64>,
    /// The period of the probe's free motion in seconds, measured as the truth's is.
    pub period: Option<f64>,
    /// The probe's free swings: (half amplitude in mesh units, duration in seconds).
    pub swings: Vec<(f64, f64)>,
    /// The dynamics corrections the run stepped with ([`crate::corrections::LIST`]'s keys).
    pub corrections: Vec<&'static str>,
}

impl MethodResult {
    /// The legend label: name, r and weights.
    pub fn label(&self) -> String {
        let mut l = self.name.clone();
        if let Some(r) = self.modes {
            l.push_str(&format!(" r={r}"));
        }
        if let Some(q) = self.quant {
            l.push_str(&format!(" {q}"));
        }
        l
    }

    /// r as written in tables: the number, or `full`.
    pub fn modes_text(&self) -> String {
        self.modes.map_or_else(|| "full".into(), |r| r.to_string())
    }
}

impl Setup {
    /// The finished method of a score.
    pub fn result(
        &self,
        name: &str,
        modes: Option<usize>,
        quant: Option<&'static str>,
        s: Score<'_>,
    ) -> MethodResult {
        let pden: f64 = s
            .truth
            .iter()
            .map(|t| {
                mean_displacement(t, &self.probe)
                    .iter()
                    .map(|x| x * x)
                    .sum::<f64>()
            })
            .sum();
        MethodResult {
            name: name.into(),
            modes,
            quant,
            phi: modes.map(|_| "f32"),
            relative_error: s.nodes.relative(),
            max_node_error: s.nodes.worst() / self.diagonal,
            probe_error: relative_l2(s.probe_num, pden),
            ms_per_step: median_ms(&s.times),
            non_finite: s.nodes.non_finite(),
            probe_path: s.probe_path,
            frames: s.frames,
            damping_scale: 1.0,
            log_decrement: None,
            period: None,
            swings: Vec::new(),
            corrections: Vec::new(),
        }
    }
}
