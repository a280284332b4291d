//! A small real scene with an embedded correction network, shared by the correction tests:
//! a linear cantilever beam clamped at x = 0 (or at both ends, where the hold is not zero), its
//! lowest modes, every node output, the eq. 6 stencil, the host's static feature data and a
//! briefly trained network.
#![allow(dead_code)]

use deepwarp_fem::fem::Model;
use deepwarp_fem::material::{self, MaterialKind};
use deepwarp_fem::mesh::generate;
use deepwarp_fem::modal::{self, ModalOptions};
use deepwarp_fem::progress::Silent;
use deepwarp_learn::asset::{Damping, ModalAsset, ModelModes};
use deepwarp_learn::features::StaticNodeData;
use deepwarp_learn::net::{MaterialTag, NetFile, WeightKind};
use deepwarp_learn::train::{TrainConfig, synthetic_correction_set, train};

pub const POISSON: f64 = 0.3;

pub struct Fixture {
    pub model: Model,
    pub data: StaticNodeData,
    /// The asset without a network.
    pub plain: ModalAsset,
}

pub fn fixture() -> Fixture {
    fixture_anchored(false)
}

/// The beam clamped at x = 0 and at x = 2: two anchor groups.
pub fn fixture_two_ends() -> Fixture {
    fixture_anchored(true)
}

fn fixture_anchored(both_ends: bool) -> Fixture {
    let mesh = generate::beam([2.0, 0.5, 0.5], [8, 2, 2]);
    let fixed = mesh
        .nodes()
        .iter()
        .flat_map(|p| [p[0] <= 1e-9 || (both_ends && p[0] >= 2.0 - 1e-9); 3])
        .collect();
    let law = material::make(MaterialKind::Linear, 1e5, POISSON).expect("constants");
    let model = Model::new(mesh, law, 1000.0, fixed).expect("model");
    let modes = modal::compute(&model, 6, &ModalOptions::default()).expect("modes");
    let buffers = ModelModes::new(&model, &modes);
    let full = buffers.view(&model, true);
    let outputs: Vec<usize> = (0..model.mesh().node_count()).collect();
    let plain = full
        .asset_for(
            &outputs,
            Damping::Rayleigh {
                alpha: 1.0,
                beta: 0.0,
            },
            false,
        )
        .expect("asset");
    let data = StaticNodeData::from_fixed_dofs(model.mesh(), model.fixed_dofs()).expect("static");
    Fixture { model, data, plain }
}

/// One briefly trained network in every weight kind: f32, i16, i8.
pub fn networks() -> Vec<NetFile> {
    let cfg = TrainConfig {
        epochs: 2,
        ..TrainConfig::default()
    };
    let (mlp, _) = train(
        &synthetic_correction_set(3000, 0.0),
        &synthetic_correction_set(300, 1.0),
        &cfg,
        &Silent,
    )
    .expect("train");
    [WeightKind::F32, WeightKind::I16, WeightKind::I8]
        .into_iter()
        .map(|k| NetFile::from_mlp(&mlp, k, MaterialTag::Corotational).expect("net"))
        .collect()
}

pub fn with_net(f: &Fixture, net: &NetFile) -> Vec<u8> {
    f.plain
        .clone()
        .with_net(&f.data, POISSON, net.to_bytes().expect("net bytes"))
        .expect("with_net")
        .to_bytes()
        .expect("asset bytes")
}
