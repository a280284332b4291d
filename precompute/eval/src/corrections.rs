//! The dynamics corrections as one list ([`LIST`]), which `build`, `eval` and the reports all
//! read: each entry names its correction (the key of its JSON fields, its scene key and its
//! `--KEY` / `--no-KEY` flags), says whether a body can have it, measures it on the body's
//! static equilibria ([`crate::damping`]) and puts its per-mode terms into an asset.
//!
//! A run asks for each correction with a [`Setting`]; the default, [`Setting::Auto`], turns it
//! on exactly when the body can have it and its static measurement shows that it helps
//! ([`ModeFit::helps`]): the fitted law reproduces the measured ratios better than no
//! correction does. The trajectory being scored is never looked at. [`Request::choose`]
//! gives one [`Decision`] per entry; [`Chosen::apply`] writes the ones that are on into an
//! asset. Adding a correction means one runtime module, its measurement in
//! [`crate::damping`] and one entry here.

use crate::damping::{self, Correction, CorrectionError, fit};
use deepwarp_fem::fem::Model;
use deepwarp_fem::material::MaterialKind;
use deepwarp_fem::progress::Progress;
use deepwarp_learn::asset::{ModalAsset, ModelModes};
use deepwarp_learn::features::StaticNodeData;
use serde::Serialize;
use serde_json::{Value, json};

/// How a run asks for one correction.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Setting {
    /// On when the body can have it and its static measurement shows it helps, measured on the
    /// entry's default number of modes.
    #[default]
    Auto,
    /// Off.
    Off,
    /// On, measured on this many of the lowest modes, whether or not it helps; a body that
    /// cannot have it is an error.
    On(usize),
}

/// What says whether a body can have a correction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyFacts {
    /// The nonlinear material the truth has.
    pub material: MaterialKind,
    /// The stiffness-proportional Rayleigh coefficient B.
    pub beta: f64,
    /// Whether the runtime steps the body with stiffness warping.
    pub warping: bool,
}

/// What a correction is measured on.
pub struct Bench<'a> {
    /// The nonlinear body.
    pub truth: &'a Model,
    /// The same body's linear model.
    pub lin: &'a Model,
    /// Its modes (every mode the asset keeps, or more).
    pub modes: &'a ModelModes,
    /// Its static node data (the unit sphere's radius sets the amplitudes).
    pub data: &'a StaticNodeData,
    /// The stiffness-proportional Rayleigh coefficient B.
    pub beta: f64,
}

/// One measured mode: the ratios a correction was fitted to, `(ρ, ratio)` with 1 meaning no
/// correction is needed, and the fitted curve `1 + κ ρ² / (1 + s ρ²)`.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeFit {
    /// `(ρ, measured ratio)` at each amplitude whose static solves converged.
    pub points: Vec<(f64, f64)>,
    /// κ of the fitted curve (0: no correction).
    pub kappa: f64,
    /// s = κ / S of the fitted curve.
    pub s: f64,
}

impl ModeFit {
    /// The fit of `points` ([`fit()`]).
    pub fn of(points: Vec<(f64, f64)>) -> Self {
        let (kappa, inv_s) = fit(&points);
        Self {
            points,
            kappa,
            s: kappa * inv_s,
        }
    }

    /// The fitted curve at ρ.
    pub fn predicted(&self, rho: f64) -> f64 {
        let x = rho * rho;
        1.0 + self.kappa * x / (1.0 + self.s * x)
    }

    /// Σ (fitted − measured)² and Σ (1 − measured)² over the points: the fitted law's residual
    /// and that of no correction.
    pub fn residuals(&self) -> (f64, f64) {
        self.points.iter().fold((0.0, 0.0), |(f, n), &(rho, r)| {
            (f + (self.predicted(rho) - r).powi(2), n + (1.0 - r).powi(2))
        })
    }
}

/// Whether a set of measured modes shows that a correction helps: some mode has a nonzero
/// fitted gain, and the fitted law's residual over every measured point is below no
/// correction's. `(helps, fitted residual, no correction's residual)`.
pub fn helps(fits: &[ModeFit]) -> (bool, f64, f64) {
    let (fitted, none) = fits
        .iter()
        .map(ModeFit::residuals)
        .fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
    let gain = fits.iter().any(|f| f.kappa > 0.0);
    (gain && fitted < none, fitted, none)
}

/// One correction's measurement.
#[derive(Debug, Clone)]
pub struct Measurement {
    /// Per mode of the bench, the runtime's (ι_j, a_j, b_j).
    pub coefficients: Vec<[f64; 3]>,
    /// Per measured mode, the points and the fitted curve.
    pub fits: Vec<ModeFit>,
    /// What the build report shows beside the coefficients, as `(key, value)`.
    pub detail: Vec<(&'static str, Value)>,
}

/// One correction, as every front end sees it.
pub struct Entry {
    /// Which correction.
    pub correction: Correction,
    /// Its key: the JSON field of its coefficients and its scene key.
    pub key: &'static str,
    /// Its flag (`--FLAG [MODES]` turns it on, `--no-FLAG` off): the key with `-` for `_`.
    pub flag: &'static str,
    /// `no-` and its flag.
    pub no_flag: &'static str,
    /// What it does, in a sentence or two (help texts).
    pub about: &'static str,
    /// The lowest modes it is measured on unless told otherwise.
    pub default_modes: usize,
    /// Whether a body can have it, measured on that many modes.
    pub check: fn(&BodyFacts, usize) -> Result<(), CorrectionError>,
    /// Measures it on that many of the bench's lowest modes.
    pub measure: fn(&Bench<'_>, usize, &dyn Progress) -> Result<Measurement, CorrectionError>,
    /// Its per-mode terms in an asset.
    pub terms: fn(&mut ModalAsset) -> &mut Vec<[f64; 3]>,
}

impl std::fmt::Debug for Entry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Entry")
            .field("key", &self.key)
            .field("default_modes", &self.default_modes)
            .finish_non_exhaustive()
    }
}

impl std::fmt::Debug for Bench<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Bench")
            .field("modes", &self.modes.count())
            .field("beta", &self.beta)
            .finish_non_exhaustive()
    }
}

/// How many corrections there are.
pub const COUNT: usize = 3;

/// Every correction, in the order the runtime's law applies them.
pub const LIST: [Entry; COUNT] = [
    Entry {
        correction: Correction::DeformationDamping,
        key: "deformation_damping",
        flag: "deformation-damping",
        no_flag: "no-deformation-damping",
        about: "the extra stiffness-proportional damping a nonlinear material shows in deformed poses, measured on its static equilibria and applied by the runtime in O(r) per step as c_j + g_j ρ²/(1 + s_j ρ²); needs a nonlinear material and Rayleigh B > 0",
        default_modes: 6,
        check: |b, m| damping::check(b.material, b.beta, m),
        measure: measure_deformation,
        terms: |a| &mut a.deformation_damping,
    },
    Entry {
        correction: Correction::PeriodCorrection,
        key: "period_correction",
        flag: "period-correction",
        no_flag: "no-period-correction",
        about: "a modal mass per mode that gives stiffness warping the period the nonlinear material has about a loaded equilibrium, measured on both's static equilibria and applied by the runtime in O(r) per step; needs a nonlinear material and warping",
        default_modes: 2,
        check: |b, m| damping::check_period(b.material, b.warping, m),
        measure: measure_period,
        terms: |a| &mut a.period_correction,
    },
    Entry {
        correction: Correction::WhirlCorrection,
        key: "whirl_correction",
        flag: "whirl-correction",
        no_flag: "no-whirl-correction",
        about: "when a deflection turns about the body's axis, keeps only the share of its centrifugal load that rotating it back to the rest frame leaves, measured at warping's static equilibria in the plane of the lowest modes; needs a nonlinear material, warping and anchors off the body's mass centroid",
        default_modes: 2,
        check: |b, m| damping::check_whirl(b.material, b.warping, m),
        measure: measure_whirl,
        terms: |a| &mut a.whirl_correction,
    },
];

/// The entry of `c`.
pub fn entry(c: Correction) -> &'static Entry {
    LIST.iter()
        .find(|e| e.correction == c)
        .expect("every correction has an entry")
}

fn measure_deformation(
    b: &Bench<'_>,
    modes: usize,
    progress: &dyn Progress,
) -> Result<Measurement, CorrectionError> {
    let (coefficients, ratios) =
        damping::coefficients(b.truth, b.lin, b.modes, b.data, b.beta, modes, progress)?;
    let pairs: Vec<Vec<[f64; 2]>> = ratios.iter().map(damping::ModeRatios::pairs).collect();
    Ok(Measurement {
        coefficients,
        fits: ratios.into_iter().map(|m| ModeFit::of(m.ratios)).collect(),
        detail: vec![("deformation_damping_ratios", json!(pairs))],
    })
}

fn measure_period(
    b: &Bench<'_>,
    modes: usize,
    progress: &dyn Progress,
) -> Result<Measurement, CorrectionError> {
    let (coefficients, stiffness) =
        damping::period_coefficients(b.truth, b.lin, b.modes, b.data, modes, progress);
    let fits = stiffness
        .iter()
        .map(|t| ModeFit::of(damping::period_ratios(t)))
        .collect();
    let triples: Vec<Vec<[f64; 3]>> = stiffness
        .iter()
        .map(|t| t.iter().map(|&(rho, t, w)| [rho, t, w]).collect())
        .collect();
    Ok(Measurement {
        coefficients,
        fits,
        detail: vec![("period_correction_stiffness", json!(triples))],
    })
}

fn measure_whirl(
    b: &Bench<'_>,
    modes: usize,
    progress: &dyn Progress,
) -> Result<Measurement, CorrectionError> {
    let w = damping::whirl_coefficients(b.truth, b.lin, b.modes, b.data, modes, progress)?;
    let fits = w
        .shares
        .iter()
        .map(|s| ModeFit::of(damping::whirl_ratios(s)))
        .collect();
    Ok(Measurement {
        coefficients: w.coefficients,
        fits,
        detail: vec![
            ("whirl_axis", json!(w.axis)),
            ("whirl_share", json!(w.shares)),
        ],
    })
}

/// The settings of every correction, in [`LIST`]'s order (default: every one [`Setting::Auto`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Request(pub [Setting; COUNT]);

impl Request {
    /// Every correction off.
    pub fn none() -> Self {
        Self([Setting::Off; COUNT])
    }

    /// The setting of `c`.
    pub fn get(&self, c: Correction) -> Setting {
        self.0[index(c)]
    }

    /// `self` with `c` set to `s`.
    pub fn with(mut self, c: Correction, s: Setting) -> Self {
        self.0[index(c)] = s;
        self
    }

    /// `self` where it says more than [`Setting::Auto`], `base` elsewhere: a command line's
    /// flags over a scene file's table.
    pub fn over(self, base: Request) -> Request {
        let mut out = base;
        for (o, s) in out.0.iter_mut().zip(self.0) {
            if s != Setting::Auto {
                *o = s;
            }
        }
        out
    }

    /// Checks every [`Setting::On`] against the body before any work.
    ///
    /// # Errors
    /// [`CorrectionError`] naming what a forced correction lacks.
    pub fn check(&self, body: &BodyFacts) -> Result<(), CorrectionError> {
        for (e, s) in LIST.iter().zip(self.0) {
            if let Setting::On(modes) = s {
                (e.check)(body, modes)?;
            }
        }
        Ok(())
    }

    /// Whether the bench has to be built: some correction is forced, or an automatic one can
    /// apply to `body` (so it has to be measured).
    pub fn needs_measuring(&self, body: &BodyFacts) -> bool {
        LIST.iter().zip(self.0).any(|(e, s)| match s {
            Setting::Off => false,
            Setting::On(_) => true,
            Setting::Auto => (e.check)(body, e.default_modes).is_ok(),
        })
    }

    /// Decides every correction on `bench` (`None` when [`Self::needs_measuring`] is false):
    /// a forced one is measured and on; an automatic one the body can have is measured and on
    /// when [`helps`]; the others are off with the reason.
    ///
    /// # Errors
    /// [`CorrectionError`] from a forced correction's check or measurement.
    pub fn choose(
        &self,
        body: &BodyFacts,
        bench: Option<&Bench<'_>>,
        progress: &dyn Progress,
    ) -> Result<Chosen, CorrectionError> {
        self.check(body)?;
        let mut decisions = Vec::with_capacity(COUNT);
        for (e, s) in LIST.iter().zip(self.0) {
            let modes = match s {
                Setting::Off => {
                    decisions.push(Decision::off(e, "turned off"));
                    continue;
                }
                Setting::On(m) => m,
                Setting::Auto => match (e.check)(body, e.default_modes) {
                    Ok(()) => e.default_modes,
                    Err(why) => {
                        decisions.push(Decision::off(e, &format!("not applicable: {why}")));
                        continue;
                    }
                },
            };
            let Some(bench) = bench else {
                decisions.push(Decision::off(e, "not measured"));
                continue;
            };
            let measured = match (e.measure)(bench, modes, progress) {
                Ok(m) => m,
                Err(why) if s == Setting::Auto => {
                    decisions.push(Decision::off(e, &format!("not applicable: {why}")));
                    continue;
                }
                Err(why) => return Err(why),
            };
            let (help, fitted, none) = helps(&measured.fits);
            let on = help || matches!(s, Setting::On(_));
            let reason = match (on, help) {
                (true, true) => "helps",
                (true, false) => "asked for (does not help)",
                _ => "does not help",
            };
            decisions.push(Decision {
                name: e.key,
                on,
                reason: reason.to_string(),
                modes: Some(modes),
                helps: Some(help),
                residual_fitted: Some(fitted),
                residual_none: Some(none),
                coefficients: if on {
                    measured.coefficients
                } else {
                    Vec::new()
                },
                detail: measured.detail,
            });
        }
        Ok(Chosen { decisions })
    }
}

/// The position of `c` in [`LIST`].
fn index(c: Correction) -> usize {
    LIST.iter()
        .position(|e| e.correction == c)
        .expect("every correction has an entry")
}

/// What was decided about one correction.
#[derive(Debug, Clone, Serialize)]
pub struct Decision {
    /// The entry's key.
    pub name: &'static str,
    /// Whether it is on.
    pub on: bool,
    /// Why: `helps`, `does not help`, `asked for (does not help)`, `turned off`, `not
    /// measured`, or `not applicable: ...` naming what the body lacks.
    pub reason: String,
    /// The lowest modes it was measured on (`null`: not measured).
    pub modes: Option<usize>,
    /// Whether the measurement shows it helps ([`helps`]).
    pub helps: Option<bool>,
    /// Σ (fitted − measured)² over the measured points.
    pub residual_fitted: Option<f64>,
    /// Σ (1 − measured)² over the measured points: no correction's residual.
    pub residual_none: Option<f64>,
    /// Per mode, the runtime's (ι_j, a_j, b_j) when on (empty when off).
    pub coefficients: Vec<[f64; 3]>,
    /// What the measurement showed beside the coefficients (the build report's fields).
    #[serde(skip)]
    pub detail: Vec<(&'static str, Value)>,
}

impl Decision {
    fn off(e: &Entry, reason: &str) -> Self {
        Self {
            name: e.key,
            on: false,
            reason: reason.to_string(),
            modes: None,
            helps: None,
            residual_fitted: None,
            residual_none: None,
            coefficients: Vec::new(),
            detail: Vec::new(),
        }
    }
}

/// Every correction's [`Decision`], in [`LIST`]'s order.
#[derive(Debug, Clone, Serialize)]
#[serde(transparent)]
pub struct Chosen {
    /// The decisions.
    pub decisions: Vec<Decision>,
}

impl Chosen {
    /// Every correction off, none measured.
    pub fn none() -> Self {
        Self {
            decisions: LIST
                .iter()
                .map(|e| Decision::off(e, "turned off"))
                .collect(),
        }
    }

    /// The keys of the corrections that are on, in [`LIST`]'s order.
    pub fn names(&self) -> Vec<&'static str> {
        self.decisions
            .iter()
            .filter(|d| d.on)
            .map(|d| d.name)
            .collect()
    }

    /// Whether any correction is on.
    pub fn any(&self) -> bool {
        self.decisions.iter().any(|d| d.on)
    }

    /// `self` with the correction of key `name` off (for an ablation run).
    pub fn without(&self, name: &str) -> Self {
        let mut out = self.clone();
        for d in out.decisions.iter_mut().filter(|d| d.name == name) {
            d.on = false;
            d.coefficients.clear();
        }
        out
    }

    /// Writes the terms of every correction that is on into `asset`, cut to its r modes, and
    /// clears the others.
    pub fn apply(&self, asset: &mut ModalAsset) {
        let r = asset.mode_count();
        for (e, d) in LIST.iter().zip(&self.decisions) {
            let terms = (e.terms)(asset);
            terms.clear();
            if d.on {
                terms.extend(d.coefficients.iter().take(r).copied());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::damping::measure_fixtures::lowest_modes;
    use deepwarp_fem::progress::Silent;

    /// The test cantilever's Neo-Hookean body, stepped with warping and Rayleigh B = 1e-3:
    /// every correction applies.
    const BODY: BodyFacts = BodyFacts {
        material: MaterialKind::NeoHookean,
        beta: 1e-3,
        warping: true,
    };

    #[test]
    fn the_list_names_each_correction_once() {
        let keys: Vec<&str> = LIST.iter().map(|e| e.key).collect();
        assert_eq!(
            keys,
            [
                "deformation_damping",
                "period_correction",
                "whirl_correction"
            ]
        );
        for e in &LIST {
            assert_eq!(entry(e.correction).key, e.key);
            assert_eq!(e.flag.replace('-', "_"), e.key);
            assert_eq!(e.no_flag, format!("no-{}", e.flag));
            assert!(e.default_modes >= e.correction.least_modes().0, "{e:?}");
        }
    }

    /// The fitted curve helps when it follows points off 1, and not when the points sit at 1
    /// (nothing to correct) or when no gain was fitted.
    #[test]
    fn helps_compares_the_fit_with_no_correction() {
        let curve = |rho: f64| 1.0 + 0.8 * rho * rho / (1.0 + 0.5 * rho * rho);
        let pts: Vec<(f64, f64)> = damping::AMPLITUDES.iter().map(|&r| (r, curve(r))).collect();
        let (yes, fitted, none) = helps(&[ModeFit::of(pts)]);
        assert!(yes && fitted < 1e-12 && none > 0.1, "{fitted} {none}");
        let flat: Vec<(f64, f64)> = damping::AMPLITUDES.iter().map(|&r| (r, 1.0)).collect();
        assert!(!helps(&[ModeFit::of(flat)]).0);
        let below: Vec<(f64, f64)> = damping::AMPLITUDES
            .iter()
            .map(|&r| (r, 1.0 - 0.1 * r))
            .collect();
        assert!(!helps(&[ModeFit::of(below)]).0);
        assert!(!helps(&[]).0);
    }

    /// On a Neo-Hookean cantilever with warping and B > 0 every correction is measured and
    /// helps; turning one off, or a linear body, leaves it off with the reason, and a forced
    /// correction the body cannot have is refused before any measurement.
    #[test]
    fn auto_turns_on_what_helps_and_says_why_the_rest_is_off() {
        let (lin, truth, modes, data, _) = lowest_modes(2);
        let bench = Bench {
            truth: &truth,
            lin: &lin,
            modes: &modes,
            data: &data,
            beta: BODY.beta,
        };
        let body = BODY;
        let auto = Request::default();
        assert!(auto.needs_measuring(&body));
        let chosen = auto.choose(&body, Some(&bench), &Silent).unwrap();
        for d in &chosen.decisions {
            assert!(d.on && d.reason == "helps", "{d:?}");
            assert!(d.residual_fitted < d.residual_none, "{d:?}");
            assert_eq!(d.coefficients.len(), 2, "{d:?}");
        }
        assert_eq!(chosen.names().len(), COUNT);

        let no_whirl = auto.with(Correction::WhirlCorrection, Setting::Off);
        let chosen = no_whirl.choose(&body, Some(&bench), &Silent).unwrap();
        assert_eq!(chosen.names(), ["deformation_damping", "period_correction"]);
        assert_eq!(chosen.decisions[2].reason, "turned off");
        // Flags over a scene's table: what the flags say wins, the table fills the rest.
        let table = Request::none().with(Correction::PeriodCorrection, Setting::On(3));
        let merged = no_whirl.over(table);
        assert_eq!(merged.get(Correction::DeformationDamping), Setting::Off);
        assert_eq!(merged.get(Correction::PeriodCorrection), Setting::On(3));
        assert_eq!(merged.get(Correction::WhirlCorrection), Setting::Off);

        let unwarped = BodyFacts {
            warping: false,
            ..body
        };
        let chosen = auto.choose(&unwarped, Some(&bench), &Silent).unwrap();
        assert_eq!(chosen.names(), ["deformation_damping"]);
        assert!(
            chosen.decisions[1]
                .reason
                .starts_with("not applicable: the period correction"),
            "{:?}",
            chosen.decisions[1]
        );

        let linear = BodyFacts {
            material: MaterialKind::Linear,
            ..body
        };
        assert!(!auto.needs_measuring(&linear));
        let chosen = auto.choose(&linear, None, &Silent).unwrap();
        assert!(!chosen.any());
        let forced = Request::none().with(Correction::PeriodCorrection, Setting::On(2));
        let e = forced.choose(&linear, None, &Silent).unwrap_err();
        assert_eq!(
            e,
            CorrectionError::LinearMaterial(Correction::PeriodCorrection)
        );
    }

    /// `apply` writes the terms of what is on, cut to the asset's modes, and clears the rest.
    #[test]
    fn apply_writes_what_is_on_and_clears_the_rest() {
        let (lin, truth, modes, data, _) = lowest_modes(2);
        let bench = Bench {
            truth: &truth,
            lin: &lin,
            modes: &modes,
            data: &data,
            beta: BODY.beta,
        };
        let body = BODY;
        let chosen = Request::default()
            .choose(&body, Some(&bench), &Silent)
            .unwrap()
            .without("period_correction");
        let full = modes.view(&lin, true);
        let outputs: Vec<usize> = (0..lin.mesh().node_count()).collect();
        let mut asset = full
            .asset_for(
                &outputs,
                deepwarp_learn::asset::Damping::Rayleigh {
                    alpha: 0.0,
                    beta: 1e-3,
                },
                true,
            )
            .unwrap();
        asset.period_correction = vec![[1.0, 1.0, 1.0]; 2];
        chosen.apply(&mut asset);
        assert_eq!(asset.deformation_damping, chosen.decisions[0].coefficients);
        assert!(asset.period_correction.is_empty());
        assert_eq!(asset.whirl_correction, chosen.decisions[2].coefficients);
    }
}
