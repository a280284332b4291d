//! Scene files: one body, one material, one time-varying load and the settings of a trajectory
//! comparison (`deepwarp eval`), as TOML (the keys are a contract: extend, don't rename):
//!
//! ```toml
//! mesh = "fixtures/meshes/beam.msh"   # relative to the scene file or absolute
//! material = "neo-hookean"
//! young = 1.0e5
//! poisson = 0.3
//! density = 1000.0
//! fix = ["x<=0.001"]                  # and/or fix_file = "path/NAME.fixed.txt"
//! rayleigh = [0.1, 0.001]
//! dt = 0.02
//! steps = 200
//! probe = "x>=0.999"
//! modes = [10, 40]                    # modal sizes to evaluate
//! net = "fixtures/nets/neo-hookean.dwn"
//! [[load]]
//! kind = "gravity"                    # gravity | nodes
//! vector = [0.0, -9.8, 0.0]
//! region = "x>=0.999"                 # for kind = "nodes"
//! time = "constant"                   # constant | ramp | step-off | sine
//! until = 1.0                         # seconds, for ramp and step-off
//! period = 1.0                        # seconds, for sine
//! ```
//!
//! Extensions (all optional): `name` and `description` (shown in reports), `output`
//! (`"all"` nodes, the default, or `"surface"`), `quant` (which network weights to evaluate,
//! default `["f32", "i16", "i8"]`), `net_i8` (an i8 file of `net`'s network, as `train` or
//! `quantize` fit it, for the i8 rows instead of `net` rounded to the nearest levels), `axis` on a load (`kind = "gravity"` only): the load
//! vector turns about this axis at `period` seconds per turn (`time` still scales it) — a
//! rotating load direction; and `kind = "circular"` (at most one per scene): a torque-like body
//! field about the axis `vector` (its length the acceleration) through `point` (default: the
//! anchors' centroid), as the training set's circular fields; and a `[corrections]` table, per
//! dynamics correction (`deformation_damping`, `period_correction`, `whirl_correction`)
//! `"auto"` (the default: on where its static measurement shows it helps), `"off"`, or the
//! number of lowest modes to measure it on (on whether or not it helps).
//!
//! Time functions s(t), multiplying the load vector at the end of each step:
//! `constant` 1; `ramp` min(t / until, 1); `step-off` 1 while t < until, then 0 (release);
//! `sine` sin(2π t / period).

use crate::corrections::{LIST, Request, Setting};
use deepwarp_fem::load::Load;
use deepwarp_fem::material::MaterialKind;
use deepwarp_fem::region::Region;
use deepwarp_learn::features::rotation::exp_so3;
use nalgebra::Vector3;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// A scene file that cannot be used, with the file and what is wrong (one line).
#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct SceneError {
    /// The scene file.
    pub path: PathBuf,
    /// What is wrong (with the line, for syntax errors).
    pub message: String,
}

/// Load kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LoadKind {
    /// A uniform acceleration, f_i = m_i g.
    Gravity,
    /// A total force shared equally by the nodes of `region`.
    Nodes,
    /// Extension: a circular (torque-like) body field about the axis `vector` through
    /// `point`: f_i = m_i |vector| â × r_i / |r_i|, r_i the offset of node i from the axis —
    /// the training set's circular fields (`traindata::fields`).
    Circular,
}

/// Time functions of a load.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum TimeShape {
    /// s = 1.
    #[default]
    Constant,
    /// s = min(t / until, 1).
    Ramp,
    /// s = 1 for t < until, else 0.
    StepOff,
    /// s = sin(2π t / period).
    Sine,
}

/// One `[[load]]` table as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneLoad {
    /// gravity or nodes.
    pub kind: LoadKind,
    /// Acceleration (gravity) or total force (nodes).
    pub vector: [f64; 3],
    /// The loaded nodes, for `kind = "nodes"`.
    pub region: Option<String>,
    /// The time function.
    #[serde(default)]
    pub time: TimeShape,
    /// Seconds, for ramp and step-off.
    pub until: Option<f64>,
    /// Seconds, for sine (and for a rotating load's turn).
    pub period: Option<f64>,
    /// Extension: the vector turns about this axis, one turn per `period` (gravity only).
    pub axis: Option<[f64; 3]>,
    /// Extension: a point on a circular load's axis (default: the anchors' centroid).
    pub point: Option<[f64; 3]>,
}

/// Which nodes are compared and output.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum SceneOutput {
    /// Every mesh node.
    #[default]
    All,
    /// The boundary surface's nodes.
    Surface,
}

/// The scene file as written (paths not yet resolved).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    name: Option<String>,
    description: Option<String>,
    mesh: PathBuf,
    material: String,
    young: f64,
    poisson: f64,
    #[serde(default = "default_density")]
    density: f64,
    #[serde(default)]
    fix: Vec<String>,
    fix_file: Option<PathBuf>,
    #[serde(default)]
    rayleigh: [f64; 2],
    dt: f64,
    steps: usize,
    probe: String,
    modes: Vec<usize>,
    net: Option<PathBuf>,
    net_i8: Option<PathBuf>,
    #[serde(default)]
    output: SceneOutput,
    quant: Option<Vec<String>>,
    phi: Option<Vec<String>>,
    #[serde(default)]
    load: Vec<SceneLoad>,
    #[serde(default)]
    corrections: std::collections::BTreeMap<String, toml::Value>,
}

fn default_density() -> f64 {
    1000.0
}

/// A validated scene with resolved paths.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The scene file it came from.
    pub path: PathBuf,
    /// Display name (the file stem unless given).
    pub name: String,
    /// Free text for reports.
    pub description: Option<String>,
    /// Mesh file (resolved).
    pub mesh: PathBuf,
    /// Nonlinear law of the truth (and the network).
    pub material: MaterialKind,
    /// Young's modulus k.
    pub young: f64,
    /// Poisson's ratio ν.
    pub poisson: f64,
    /// Density ρ.
    pub density: f64,
    /// Anchor regions.
    pub fix: Vec<String>,
    /// Anchored-DOF file (resolved).
    pub fix_file: Option<PathBuf>,
    /// Rayleigh damping C = a M + b K0.
    pub rayleigh: [f64; 2],
    /// Time step.
    pub dt: f64,
    /// Number of steps.
    pub steps: usize,
    /// The probed nodes (their mean displacement is the trajectory).
    pub probe: Region,
    /// The probe as written.
    pub probe_text: String,
    /// Modal sizes, ascending, distinct.
    pub modes: Vec<usize>,
    /// Network file (resolved), if the scene evaluates DeepWarp.
    pub net: Option<PathBuf>,
    /// The i8 file of the same network the i8 rows use (resolved); without it they round `net`
    /// to the nearest levels.
    pub net_i8: Option<PathBuf>,
    /// Output nodes.
    pub output: SceneOutput,
    /// Network weight kinds to evaluate: "f32", "i16", "i8".
    pub quant: Vec<String>,
    /// Storage of Φ to evaluate beside f32: "f16", "i16" (each its own method, field `phi`).
    pub phi: Vec<String>,
    /// The loads.
    pub loads: Vec<SceneLoad>,
    /// How each dynamics correction is asked for (every one automatic unless the scene's
    /// `[corrections]` table says otherwise).
    pub corrections: Request,
}

/// A `[corrections]` table: per key of [`crate::corrections::LIST`], `"auto"`, `"off"` or
/// the number of lowest modes to measure it on (on whether or not it helps).
fn corrections_of(
    table: &std::collections::BTreeMap<String, toml::Value>,
) -> Result<Request, String> {
    let mut request = Request::default();
    for (key, value) in table {
        let Some(e) = LIST.iter().find(|e| e.key == key.as_str()) else {
            let keys: Vec<&str> = LIST.iter().map(|e| e.key).collect();
            return Err(format!(
                "corrections: unknown key '{key}' (one of {})",
                keys.join(", ")
            ));
        };
        let setting = match value {
            toml::Value::String(s) if s == "auto" => Setting::Auto,
            toml::Value::String(s) if s == "off" => Setting::Off,
            toml::Value::Integer(n) if *n >= e.correction.least_modes().0 as i64 => {
                Setting::On(*n as usize)
            }
            _ => {
                let value = match value {
                    toml::Value::String(s) => format!("\"{s}\""),
                    toml::Value::Integer(n) => n.to_string(),
                    v => format!("a {}", v.type_str()),
                };
                return Err(format!(
                    "corrections: {key} = {value}: \"auto\", \"off\" or the modes to measure it on (at least {})",
                    e.correction.least_modes().1
                ));
            }
        };
        request = request.with(e.correction, setting);
    }
    Ok(request)
}

fn resolve(base: &Path, p: &Path) -> PathBuf {
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        base.join(p)
    }
}

/// The 1-based line of byte offset `at` in `text`.
fn line_of(text: &str, at: usize) -> usize {
    1 + text.as_bytes()[..at.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
}

impl Scene {
    /// The modes of the configuration `eval` scores as `deepwarp` at r = `kept` (the largest
    /// of [`Self::modes`] when `None`): `(computed, kept)`, the largest r being what `eval`
    /// computes and measures the corrections on, cut to `kept`.
    ///
    /// # Errors
    /// A one-line reason when the scene evaluates no DeepWarp (no `net`, or no modes) or
    /// `kept` is not one of its r.
    pub fn deepwarp_modes(&self, kept: Option<usize>) -> Result<(usize, usize), String> {
        let Some(&largest) = self.modes.last() else {
            return Err("the scene evaluates no modal size (modes = [])".into());
        };
        if self.net.is_none() {
            return Err("the scene has no net, so eval scores no deepwarp on it".into());
        }
        match kept {
            None => Ok((largest, largest)),
            Some(r) if self.modes.contains(&r) => Ok((largest, r)),
            Some(r) => Err(format!(
                "--modes {r}: the scene evaluates r = {:?}; build one of those",
                self.modes
            )),
        }
    }

    /// Reads and validates a scene file.
    ///
    /// # Errors
    /// [`SceneError`] naming the file and the problem: unreadable, bad TOML (with its line),
    /// an unknown or missing key, or a value out of range.
    pub fn read(path: &Path) -> Result<Scene, SceneError> {
        let err = |message: String| SceneError {
            path: path.to_path_buf(),
            message,
        };
        let text = std::fs::read_to_string(path).map_err(|e| err(e.to_string()))?;
        let raw: RawScene = toml::from_str(&text).map_err(|e| {
            let msg = e.message().trim().replace('\n', " ");
            match e.span() {
                Some(s) => err(format!("line {}: {msg}", line_of(&text, s.start))),
                None => err(msg),
            }
        })?;
        let base = path.parent().unwrap_or(Path::new("."));
        Self::validate(raw, path, base).map_err(err)
    }

    fn validate(raw: RawScene, path: &Path, base: &Path) -> Result<Scene, String> {
        let material: MaterialKind = raw.material.parse().map_err(|e| format!("material: {e}"))?;
        let finite_pos = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(format!("{name} = {v}: must be finite and > 0"))
            }
        };
        finite_pos("young", raw.young)?;
        finite_pos("density", raw.density)?;
        finite_pos("dt", raw.dt)?;
        if !(raw.poisson > -1.0 && raw.poisson < 0.5) {
            return Err(format!("poisson = {}: must be in (-1, 0.5)", raw.poisson));
        }
        if raw.rayleigh.iter().any(|c| !c.is_finite() || *c < 0.0) {
            return Err(format!(
                "rayleigh = {:?}: coefficients must be finite and >= 0",
                raw.rayleigh
            ));
        }
        if raw.steps == 0 {
            return Err("steps = 0: at least one step".into());
        }
        if raw.fix.is_empty() && raw.fix_file.is_none() {
            return Err("no anchors: give fix = [\"REGION\", …] or fix_file".into());
        }
        for r in &raw.fix {
            r.parse::<Region>().map_err(|e| format!("fix: {e}"))?;
        }
        let probe: Region = raw.probe.parse().map_err(|e| format!("probe: {e}"))?;
        let mut modes = raw.modes.clone();
        if modes.contains(&0) {
            return Err("modes: every modal size must be at least 1".into());
        }
        modes.sort_unstable();
        modes.dedup();
        let quant = raw
            .quant
            .clone()
            .unwrap_or_else(|| vec!["f32".into(), "i16".into(), "i8".into()]);
        for q in &quant {
            if !matches!(q.as_str(), "f32" | "i16" | "i8") {
                return Err(format!("quant: '{q}' is not one of f32, i16, i8"));
            }
        }
        if raw.net_i8.is_some() && raw.net.is_none() {
            return Err("net_i8: an i8 file of the scene's network needs `net` too".into());
        }
        let phi = raw.phi.clone().unwrap_or_else(|| vec!["f32".into()]);
        for p in &phi {
            if !matches!(p.as_str(), "f32" | "f16" | "i16") {
                return Err(format!("phi: '{p}' is not one of f32, f16, i16"));
            }
        }
        if raw.load.is_empty() {
            return Err("no [[load]]: a scene needs at least one load".into());
        }
        for (n, l) in raw.load.iter().enumerate() {
            let at = format!("load {}", n + 1);
            if !l.vector.iter().all(|x| x.is_finite()) {
                return Err(format!("{at}: vector must be finite"));
            }
            if l.point.is_some() && l.kind != LoadKind::Circular {
                return Err(format!("{at}: point is only for kind = \"circular\""));
            }
            if let Some(p) = l.point
                && !p.iter().all(|x| x.is_finite())
            {
                return Err(format!("{at}: point must be finite"));
            }
            if l.kind == LoadKind::Circular && l.vector.iter().all(|&x| x == 0.0) {
                return Err(format!(
                    "{at}: a circular load's vector (its axis) must be nonzero"
                ));
            }
            match (l.kind, &l.region) {
                (LoadKind::Nodes, None) => {
                    return Err(format!("{at}: kind = \"nodes\" needs region"));
                }
                (LoadKind::Nodes, Some(r)) => {
                    r.parse::<Region>().map_err(|e| format!("{at}: {e}"))?;
                }
                (LoadKind::Gravity | LoadKind::Circular, Some(_)) => {
                    return Err(format!("{at}: region is only for kind = \"nodes\""));
                }
                (LoadKind::Gravity | LoadKind::Circular, None) => {}
            }
            let needs_until = matches!(l.time, TimeShape::Ramp | TimeShape::StepOff);
            match l.until {
                Some(u) if !(u.is_finite() && u > 0.0) => {
                    return Err(format!("{at}: until = {u}: must be finite and > 0"));
                }
                None if needs_until => {
                    return Err(format!("{at}: time = ramp / step-off needs until"));
                }
                _ => {}
            }
            let needs_period = l.time == TimeShape::Sine || l.axis.is_some();
            match l.period {
                Some(p) if !(p.is_finite() && p > 0.0) => {
                    return Err(format!("{at}: period = {p}: must be finite and > 0"));
                }
                None if needs_period => {
                    return Err(format!("{at}: time = sine or axis needs period"));
                }
                _ => {}
            }
            if let Some(a) = l.axis {
                if l.kind != LoadKind::Gravity {
                    return Err(format!("{at}: axis is only for kind = \"gravity\""));
                }
                let n2: f64 = a.iter().map(|x| x * x).sum();
                if !(n2.is_finite() && n2 > 0.0) {
                    return Err(format!("{at}: axis must be finite and nonzero"));
                }
            }
        }
        if raw
            .load
            .iter()
            .filter(|l| l.kind == LoadKind::Circular)
            .count()
            > 1
        {
            return Err(
                "at most one [[load]] of kind = \"circular\" (the runtime takes one field)".into(),
            );
        }
        let corrections = corrections_of(&raw.corrections)?;
        let name = raw.name.clone().unwrap_or_else(|| {
            path.file_stem()
                .map_or_else(|| "scene".into(), |s| s.to_string_lossy().into_owned())
        });
        Ok(Scene {
            path: path.to_path_buf(),
            name,
            description: raw.description,
            mesh: resolve(base, &raw.mesh),
            material,
            young: raw.young,
            poisson: raw.poisson,
            density: raw.density,
            fix: raw.fix,
            fix_file: raw.fix_file.as_deref().map(|p| resolve(base, p)),
            rayleigh: raw.rayleigh,
            dt: raw.dt,
            steps: raw.steps,
            probe,
            probe_text: raw.probe,
            modes,
            net: raw.net.as_deref().map(|p| resolve(base, p)),
            net_i8: raw.net_i8.as_deref().map(|p| resolve(base, p)),
            output: raw.output,
            quant,
            phi,
            loads: raw.load,
            corrections,
        })
    }
}

impl SceneLoad {
    /// The time function's value at t.
    pub fn scale(&self, t: f64) -> f64 {
        match self.time {
            TimeShape::Constant => 1.0,
            TimeShape::Ramp => (t / self.until.unwrap_or(1.0)).min(1.0),
            TimeShape::StepOff => {
                if t < self.until.unwrap_or(f64::INFINITY) {
                    1.0
                } else {
                    0.0
                }
            }
            TimeShape::Sine => (std::f64::consts::TAU * t / self.period.unwrap_or(1.0)).sin(),
        }
    }

    /// The load vector at t: the time function times the vector, turned about `axis` by
    /// 2π t / period if the load rotates.
    pub fn vector_at(&self, t: f64) -> [f64; 3] {
        let v = Vector3::from(self.vector) * self.scale(t);
        let v = match (self.axis, self.period) {
            (Some(a), Some(p)) => {
                let axis = Vector3::from(a).normalize();
                exp_so3(&(axis * (std::f64::consts::TAU * t / p))) * v
            }
            _ => v,
        };
        v.into()
    }

    /// This load at time t as a host [`Load`], or `None` for a circular load (see
    /// [`SceneLoad::circular_at`]).
    ///
    /// # Panics
    /// If a `nodes` load's region does not parse (validated on read).
    pub fn at(&self, t: f64) -> Option<Load> {
        let v = self.vector_at(t);
        Some(match self.kind {
            LoadKind::Circular => return None,
            LoadKind::Gravity => Load::Gravity(v),
            LoadKind::Nodes => Load::Nodes {
                region: self
                    .region
                    .as_deref()
                    .unwrap_or_default()
                    .parse()
                    .expect("validated on read"),
                force: v,
            },
        })
    }

    /// A circular load at time t: (unit axis, point on the axis, acceleration magnitude), the
    /// point defaulting to `anchor_centroid`. `None` for other kinds.
    pub fn circular_at(
        &self,
        t: f64,
        anchor_centroid: [f64; 3],
    ) -> Option<([f64; 3], [f64; 3], f64)> {
        if self.kind != LoadKind::Circular {
            return None;
        }
        let a = Vector3::from(self.vector);
        let n = a.norm();
        Some((
            (a / n).into(),
            self.point.unwrap_or(anchor_centroid),
            n * self.scale(t),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"
mesh = "beam.msh"
material = "neo-hookean"
young = 1.0e5
poisson = 0.3
fix = ["x<=0.001"]
rayleigh = [0.1, 0.001]
dt = 0.02
steps = 200
probe = "x>=5.999"
modes = [40, 10, 40]
net = "nets/nh.dwn"
[[load]]
kind = "gravity"
vector = [0.0, -9.8, 0.0]
time = "step-off"
until = 1.0
[[load]]
kind = "nodes"
vector = [0.0, 0.0, 2.0]
region = "x>=5.999"
time = "sine"
period = 0.5
"#;

    fn write(dir: &Path, text: &str) -> PathBuf {
        let p = dir.join("s.toml");
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn reads_the_issue_schema_and_resolves_paths() {
        let dir = tempfile::tempdir().unwrap();
        let s = Scene::read(&write(dir.path(), GOOD)).unwrap();
        assert_eq!(s.mesh, dir.path().join("beam.msh"));
        assert_eq!(s.net, Some(dir.path().join("nets/nh.dwn")));
        assert_eq!(s.modes, vec![10, 40]);
        assert_eq!(s.density, 1000.0);
        assert_eq!(s.material, MaterialKind::NeoHookean);
        assert_eq!(s.quant, vec!["f32", "i16", "i8"]);
        assert_eq!(s.name, "s");
        assert_eq!(s.loads.len(), 2);
        let g = &s.loads[0];
        assert_eq!(g.vector_at(0.5), [0.0, -9.8, 0.0]);
        assert_eq!(g.vector_at(1.0), [0.0, 0.0, 0.0]);
        let n = &s.loads[1];
        assert!((n.vector_at(0.125)[2] - 2.0).abs() < 1e-12);
        assert!(n.vector_at(0.25)[2].abs() < 1e-12);
    }

    #[test]
    fn time_functions_and_rotation() {
        let l = SceneLoad {
            kind: LoadKind::Gravity,
            vector: [0.0, -1.0, 0.0],
            region: None,
            time: TimeShape::Ramp,
            until: Some(2.0),
            period: Some(4.0),
            axis: Some([1.0, 0.0, 0.0]),
            point: None,
        };
        assert_eq!(l.scale(1.0), 0.5);
        assert_eq!(l.scale(3.0), 1.0);
        // A quarter turn about x after one second: (0, -1, 0) → (0, 0, -1), at ramp 0.5.
        let v = l.vector_at(1.0);
        assert!(v[0].abs() < 1e-12 && v[1].abs() < 1e-12 && (v[2] + 0.5).abs() < 1e-12);
    }

    #[test]
    fn circular_loads_default_their_point_to_the_anchors() {
        let dir = tempfile::tempdir().unwrap();
        let text = GOOD.replace(
            "kind = \"nodes\"\nvector = [0.0, 0.0, 2.0]\nregion = \"x>=5.999\"",
            "kind = \"circular\"\nvector = [0.0, 0.0, 2.0]",
        );
        let s = Scene::read(&write(dir.path(), &text)).unwrap();
        let c = &s.loads[1];
        assert!(c.at(0.1).is_none());
        let (axis, point, magnitude) = c.circular_at(0.125, [0.0, 0.5, 0.5]).unwrap();
        assert_eq!((axis, point), ([0.0, 0.0, 1.0], [0.0, 0.5, 0.5]));
        assert!((magnitude - 2.0).abs() < 1e-12); // sin(2π · 0.125 / 0.5) = 1
        let with_point = text.replace("period = 0.5", "period = 0.5\npoint = [1.0, 2.0, 3.0]");
        let s = Scene::read(&write(dir.path(), &with_point)).unwrap();
        assert_eq!(
            s.loads[1].circular_at(0.1, [0.0; 3]).unwrap().1,
            [1.0, 2.0, 3.0]
        );
        assert!(s.loads[0].circular_at(0.1, [0.0; 3]).is_none());
    }

    #[test]
    fn rejects_bad_scenes_with_one_line() {
        let dir = tempfile::tempdir().unwrap();
        let cases: Vec<(String, &str)> = vec![
            (GOOD.replace("dt = 0.02", "dt = -1.0"), "dt"),
            (GOOD.replace("steps = 200", "steps = 0"), "steps"),
            (GOOD.replace("neo-hookean", "rubber"), "material"),
            (GOOD.replace("modes = [40, 10, 40]", "modes = [0]"), "modes"),
            (GOOD.replace("poisson = 0.3", "poisson = 0.5"), "poisson"),
            (
                GOOD.replace("probe = \"x>=5.999\"", "probe = \"q>1\""),
                "probe",
            ),
            (GOOD.replace("until = 1.0", ""), "until"),
            (GOOD.replace("period = 0.5", ""), "period"),
            (GOOD.replace("region = \"x>=5.999\"", ""), "region"),
            (
                GOOD.replace("kind = \"gravity\"", "kind = \"wind\""),
                "line",
            ),
            (GOOD.replace("dt = 0.02", "dt = 0.02\nspeed = 3"), "speed"),
            (GOOD.replace("steps = 200", "steps = [1"), "line"),
            (GOOD.replace("fix = [\"x<=0.001\"]", ""), "anchors"),
            (
                GOOD.replace("time = \"sine\"", "time = \"sine\"\naxis = [1.0, 0.0, 0.0]"),
                "axis",
            ),
            (
                GOOD.replace(
                    "time = \"sine\"",
                    "time = \"sine\"\npoint = [1.0, 0.0, 0.0]",
                ),
                "point",
            ),
        ];
        for (text, needle) in cases {
            let e = Scene::read(&write(dir.path(), &text))
                .unwrap_err()
                .to_string();
            assert!(!e.contains('\n'), "one line: {e}");
            assert!(e.contains(needle), "'{needle}' not in: {e}");
            assert!(e.contains("s.toml"), "names the file: {e}");
        }
        let e = Scene::read(&dir.path().join("missing.toml")).unwrap_err();
        assert!(e.to_string().contains("missing.toml"));
    }
}
