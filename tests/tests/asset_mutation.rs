//! Assets with bytes changed, loaded by the runtime (`Model::from_bytes`) and decoded by the
//! host (`ModalAsset::from_bytes`): each is an error or a valid load, never a panic, and a
//! model that does load steps without panicking. Two kinds of damage: raw edits, which the CRC
//! catches, and edits resealed with a fresh length and CRC, which reach the header, section
//! table, count, index, float, network and render-mesh checks behind it.

mod correction_support;

use correction_support::{fixture, networks, with_net};
use deepwarp_fem::mesh::embed::embed;
use deepwarp_fem::mesh::surface::SurfaceMesh;
use deepwarp_learn::asset::{ModalAsset, RenderSection};
use deepwarp_runtime::model::{CRC_FIELD, model_crc};
use deepwarp_runtime::{Load, Model, Prepared, SectionKind, State, copy_aligned};
use proptest::prelude::*;
use std::sync::OnceLock;

/// The plain asset, one with each kind of network (f32, i16, i8), and one with a render mesh
/// (the fixture's boundary surface, subdivided once).
fn assets() -> &'static [Vec<u8>] {
    static ASSETS: OnceLock<Vec<Vec<u8>>> = OnceLock::new();
    ASSETS.get_or_init(|| {
        let f = fixture();
        let mut all = vec![f.plain.to_bytes().expect("plain asset")];
        all.extend(networks().iter().map(|n| with_net(&f, n)));
        let mesh = f.model.mesh();
        let surface = SurfaceMesh::boundary(mesh).subdivided(1);
        let embedding = embed(mesh, surface.vertices()).expect("embedding");
        let section =
            RenderSection::new(mesh, &surface, &embedding, &f.plain).expect("render section");
        let render = f.plain.clone().with_render(section).expect("render asset");
        all.push(render.to_bytes().expect("render asset bytes"));
        all
    })
}

const ASSETS: usize = 5;

/// Loads `bytes` from aligned storage, steps a loaded model a few times in a state sized for
/// `original` (a caller's fixed budget), and decodes `bytes` on the host; only the absence of
/// a panic is asserted, plus that a model which loads either gets a state or refuses one.
fn exercise(bytes: &[u8], original: &[u8]) {
    let mut aligned = vec![0u8; bytes.len() + 15];
    let Ok(file) = copy_aligned(bytes, &mut aligned) else {
        return;
    };
    if let Ok(model) = Model::from_bytes(file) {
        let budget =
            Model::from_bytes(copy_aligned(original, &mut vec![0u8; original.len() + 15]).unwrap())
                .unwrap()
                .state_len();
        let mut shared = vec![0.0f32; model.prepared_len()];
        let Ok(prepared) = Prepared::new(&model, &mut shared) else {
            return;
        };
        let mut words = vec![0.0f32; budget.max(model.state_len())];
        if let Ok(mut state) = State::new(&model, &prepared, &mut words) {
            let mut out = vec![0.0; model.output_len()];
            for dt in [0.01, 0.01, 1.0] {
                let _ = model.step(&mut state, dt, Load::uniform([0.0, -9.81, 0.0]), &mut out);
            }
            let mut xyz = vec![0.0; 3 * model.render_vertex_count()];
            if model.render_positions(&out, &mut xyz, 3).is_ok() {
                let mut normals = vec![0.0; xyz.len()];
                let _ = model.render_normals(&xyz, 3, &mut normals, 3);
            }
        }
    }
    let _ = ModalAsset::from_bytes(bytes);
}

/// Writes the file length and CRC for the edited bytes.
fn reseal(bytes: &mut [u8]) {
    let len = bytes.len() as u32;
    bytes[8..12].copy_from_slice(&len.to_le_bytes());
    let crc = model_crc(bytes);
    bytes[CRC_FIELD].copy_from_slice(&crc.to_le_bytes());
}

fn edits() -> impl Strategy<Value = Vec<(usize, u8)>> {
    prop::collection::vec((any::<usize>(), 1u8..=255), 1..5)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn flipped_bytes_are_refused_or_load(which in 0usize..ASSETS, flips in edits()) {
        let original = &assets()[which];
        let mut bytes = original.clone();
        for &(at, x) in &flips {
            let i = at % bytes.len();
            bytes[i] ^= x;
        }
        exercise(&bytes, original);
    }

    #[test]
    fn resealed_edits_are_refused_or_load(which in 0usize..ASSETS, flips in edits()) {
        let original = &assets()[which];
        let mut bytes = original.clone();
        for &(at, x) in &flips {
            // Everything after the CRC field: the header's counts, the table, the sections.
            let i = CRC_FIELD.end + at % (bytes.len() - CRC_FIELD.end);
            bytes[i] ^= x;
        }
        reseal(&mut bytes);
        exercise(&bytes, original);
    }

    #[test]
    fn truncated_assets_are_refused(which in 0usize..ASSETS, keep in any::<usize>()) {
        let original = &assets()[which];
        let keep = keep % original.len();
        let mut aligned = vec![0u8; keep + 15];
        let file = copy_aligned(&original[..keep], &mut aligned).unwrap();
        prop_assert!(Model::from_bytes(file).is_err());
        prop_assert!(ModalAsset::from_bytes(&original[..keep]).is_err());
    }
}

/// The byte range of section `kind` in a writer's file (from the section table).
fn section_range(bytes: &[u8], kind: SectionKind) -> std::ops::Range<usize> {
    let word = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
    let count = word(40);
    let entry = (0..count)
        .map(|i| 64 + 16 * i)
        .find(|&e| word(e) == kind as usize)
        .expect("section present");
    word(entry + 8)..word(entry + 8) + word(entry + 12)
}

/// Every render-section word with its high byte changed, resealed: the load refuses it, or
/// the model it gives renders finite positions and normals for finite displacements (the
/// load's checks leave no render call that can overflow or index out of range).
#[test]
fn render_section_edits_are_refused_or_render_finite() {
    let original = &assets()[ASSETS - 1];
    let mut loaded = 0;
    for kind in [
        SectionKind::RenderWeights,
        SectionKind::RenderVertices,
        SectionKind::RenderTriangles,
        SectionKind::RenderNodes,
    ] {
        for at in section_range(original, kind).step_by(4) {
            for flip in [0x01u8, 0x40, 0x80] {
                let mut bytes = original.clone();
                bytes[at + 3] ^= flip;
                reseal(&mut bytes);
                let mut aligned = vec![0u8; bytes.len() + 15];
                let file = copy_aligned(&bytes, &mut aligned).unwrap();
                let Ok(model) = Model::from_bytes(file) else {
                    continue;
                };
                loaded += 1;
                let u: Vec<f32> = (0..model.output_len()).map(|i| (i % 7) as f32).collect();
                let mut xyz = vec![0.0f32; 3 * model.render_vertex_count()];
                model.render_positions(&u, &mut xyz, 3).unwrap();
                assert!(xyz.iter().all(|x| x.is_finite()), "{kind} byte {at}");
                let mut n = vec![0.0f32; xyz.len()];
                model.render_normals(&xyz, 3, &mut n, 3).unwrap();
                assert!(n.iter().all(|x| x.is_finite()), "{kind} byte {at}");
            }
        }
    }
    // Some edits (a rest coordinate's sign, a triangle index within range) leave a valid
    // model; the loop above must have rendered some.
    assert!(loaded > 0);
}
