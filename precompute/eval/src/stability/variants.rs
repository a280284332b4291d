//! The asset the stress cases step and its variants — the asset itself, a stiffer one, one
//! rebuilt at ν = 0.49 — with the reference load every case's load is a multiple of.
//!
//! **Variants of the asset.** Stiffness: K is linear in Young's modulus k and M does not
//! depend on it, so scaling k by s leaves Φ unchanged and scales every λ_j by s; the stiff
//! cases decode the asset ([`ModalAsset::from_bytes`]), multiply λ_j by s = k / k_asset,
//! recompute Rayleigh damping c_j = α + β s λ_j from the build metadata, and re-encode it in
//! memory — exact, and no mesh needed. Poisson's ratio changes the mode shapes, so ν = 0.49
//! rebuilds the modes from the mesh named in the asset's metadata (skipped, with the reason,
//! when the mesh is not there), keeping the asset's output nodes, warping flag and embedded
//! network.
//!
//! **The reference load.** [`Base`] also holds g_ref, the magnitude of the gravity along −y
//! that every case's load is a multiple of (`cases.rs`), from the asset's static linear
//! response q* = Λ⁻¹ Φᵀ M g ([`modal_force`], [`static_q`], [`max_output`]).

use crate::body::Body;
use crate::error::{EvalError, invalid};
use crate::storage::model_of;
use deepwarp_fem::material::MaterialKind;
use deepwarp_fem::modal::{self, ModalOptions};
use deepwarp_learn::asset::{Damping, ModalAsset, ModelModes};
use deepwarp_learn::features::StaticNodeData;

/// Which asset a case steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Variant {
    Asset,
    Stiffness(f64),
    Poisson(f64),
}

/// What the build metadata says about the body (all optional: an asset may carry none).
pub(crate) struct Provenance {
    pub young: Option<f64>,
    pub poisson: Option<f64>,
    pub rayleigh: Option<[f64; 2]>,
    pub material: Option<MaterialKind>,
    pub body: Option<Body>,
}

/// Reads the provenance from an asset's metadata (`deepwarp_learn::asset::Provenance`, written
/// by `deepwarp build`); an asset without complete build metadata gives an empty provenance,
/// and the cases that need it are skipped.
fn read_provenance(bytes: &[u8]) -> Provenance {
    match deepwarp_learn::asset::Provenance::from_asset(bytes) {
        Ok(p) => Provenance {
            young: Some(p.young),
            poisson: Some(p.poisson),
            rayleigh: Some(p.rayleigh),
            material: p.material.parse().ok(),
            body: Some(Body::from_provenance(&p)),
        },
        Err(_) => Provenance {
            young: None,
            poisson: None,
            rayleigh: None,
            material: None,
            body: None,
        },
    }
}

/// The decoded asset and the numbers every case needs.
pub(crate) struct Base {
    pub asset: ModalAsset,
    pub prov: Provenance,
    /// ρ · `Net::correction_bound` (= ρ B u_max) with a network.
    pub guard_bound: Option<f64>,
    /// Training maximum of |ũ| (mesh units) with a network.
    pub training_max_u: Option<f64>,
    /// Max |ũ| of the static linear response to a unit g along −y.
    pub unit_static_u: f64,
    pub g_ref: f64,
}

/// Modal force of a uniform acceleration g (Σ_a g_a Φᵀ M e_a).
pub fn modal_force(asset: &ModalAsset, g: [f64; 3]) -> Vec<f64> {
    (0..asset.mode_count())
        .map(|j| (0..3).map(|a| asset.uniform_projection[a][j] * g[a]).sum())
        .collect()
}

/// q* = Λ⁻¹ f (0 for a mode with λ = 0).
pub fn static_q(asset: &ModalAsset, f: &[f64]) -> Vec<f64> {
    f.iter()
        .zip(&asset.eigenvalues)
        .map(|(&f, &l)| if l > 0.0 { f / l } else { 0.0 })
        .collect()
}

/// Largest |Φ_o q| over the output nodes.
pub fn max_output(asset: &ModalAsset, q: &[f64]) -> f64 {
    let r = asset.mode_count();
    asset
        .output_nodes
        .iter()
        .map(|&o| {
            (0..3)
                .map(|a| {
                    let row = &asset.mode_rows[(3 * o + a) * r..(3 * o + a + 1) * r];
                    row.iter().zip(q).map(|(p, q)| p * q).sum::<f64>().powi(2)
                })
                .sum::<f64>()
                .sqrt()
        })
        .fold(0.0, f64::max)
}

impl Base {
    pub(super) fn new(bytes: &[u8]) -> Result<Self, EvalError> {
        let asset = ModalAsset::from_bytes(bytes)
            .map_err(|e| EvalError::Invalid(format!("invalid asset: {e}")))?;
        let prov = read_provenance(bytes);
        let owned = model_of(bytes)?;
        let scene = owned.model();
        let (guard_bound, training_max_u) = match (scene.net(), &asset.net) {
            (Some(net), Some(sec)) => {
                let rho = sec.sphere_radius;
                (
                    Some(rho * f64::from(net.correction_bound())),
                    Some(rho * f64::from(net.feature_range().1[0])),
                )
            }
            _ => (None, None),
        };
        let unit_static_u = max_output(
            &asset,
            &static_q(&asset, &modal_force(&asset, [0.0, -1.0, 0.0])),
        );
        if !(unit_static_u > 0.0 && unit_static_u.is_finite()) {
            invalid!("the asset's output nodes do not move under a load along -y");
        }
        let target = match training_max_u {
            Some(t) if t > 0.0 => t,
            _ => {
                let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
                for x in &asset.rest_positions {
                    for a in 0..3 {
                        lo[a] = lo[a].min(x[a]);
                        hi[a] = hi[a].max(x[a]);
                    }
                }
                0.1 * (0..3).map(|a| (hi[a] - lo[a]).powi(2)).sum::<f64>().sqrt()
            }
        };
        Ok(Self {
            g_ref: target / unit_static_u,
            asset,
            prov,
            guard_bound,
            training_max_u,
            unit_static_u,
        })
    }

    /// The asset a case steps, or why it is skipped.
    pub(super) fn variant(&self, v: Variant) -> Result<Result<ModalAsset, String>, EvalError> {
        match v {
            Variant::Asset => Ok(Ok(self.asset.clone())),
            Variant::Stiffness(k) => {
                let Some(k0) = self.prov.young else {
                    return Ok(Err("the asset's metadata gives no Young's modulus".into()));
                };
                let s = k / k0;
                let mut a = self.asset.clone();
                for l in &mut a.eigenvalues {
                    *l *= s;
                }
                // The deformation damping's gains are β λ_j κ_j: they scale with λ_j.
                for c in &mut a.deformation_damping {
                    c[1] *= s;
                }
                // The period correction's are not: its ρ_f is the load's linear answer, which
                // shrinks as λ grows.
                if let Some([alpha, beta]) = self.prov.rayleigh {
                    a.damping = Damping::Rayleigh { alpha, beta };
                }
                Ok(Ok(a))
            }
            Variant::Poisson(nu) => self.rebuild_with_poisson(nu),
        }
    }

    fn rebuild_with_poisson(&self, nu: f64) -> Result<Result<ModalAsset, String>, EvalError> {
        let Some(body) = &self.prov.body else {
            return Ok(Err("the asset's metadata names no mesh".into()));
        };
        if !body.mesh.is_file() {
            return Ok(Err(format!(
                "the asset's mesh {} is not available",
                body.mesh.display()
            )));
        }
        let mut body = body.clone();
        body.poisson = nu;
        let model = body.build(MaterialKind::Linear, true)?;
        let modes = modal::compute(&model, self.asset.mode_count(), &ModalOptions::default())?;
        let buffers = ModelModes::new(&model, &modes);
        let full = buffers.view(&model, self.asset.stencil.is_some());
        let outputs: Vec<usize> = self
            .asset
            .output_nodes
            .iter()
            .map(|&o| self.asset.node_ids[o])
            .collect();
        if outputs.iter().any(|&i| i >= model.mesh().node_count()) {
            invalid!(
                "the asset's node ids do not fit its mesh {}",
                body.mesh.display()
            );
        }
        let damping = match self.prov.rayleigh {
            Some([alpha, beta]) => Damping::Rayleigh { alpha, beta },
            None => self.asset.damping.clone(),
        };
        let mut a = full.asset_for(&outputs, damping, self.asset.warping)?;
        if let Some(net) = &self.asset.net {
            let data = StaticNodeData::from_fixed_dofs(model.mesh(), model.fixed_dofs())?;
            a = a.with_net(&data, nu, net.network.clone())?;
        }
        Ok(Ok(a))
    }
}
