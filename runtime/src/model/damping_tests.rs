//! The deformation damping: the step follows its formula exactly, an asset without it (or
//! with zero gains) steps as before, it never adds energy, and bad coefficients do not load.

extern crate std;

use std::vec;
use std::vec::Vec;

use super::*;
use crate::Load;
use crate::newmark::{self, ModeState};

/// A one-node, two-mode asset with damping `c` and deformation coefficients `deformation`
/// (6 entries, or none).
fn asset(c: [f32; 2], deformation: &[f32]) -> Vec<u8> {
    let writer = AssetWriter::new(
        ModeSections {
            eigenvalues: &[4.0, 90.0],
            damping: &c,
            mode_rows: &[0.0, 0.0, 1.0, 0.0, 0.0, 1.0],
            uniform_projection: &[0.0, 0.0, 0.5, 0.5, 0.0, 0.0],
        },
        NodeSections {
            masses: &[0.25],
            rest_positions: &[1.0, 0.0, 0.0],
            node_ids: &[0],
            output_nodes: &[0],
        },
    )
    .deformation_damping(deformation);
    let len = writer.encoded_len().unwrap();
    let mut file = vec![0u8; len + 16];
    let at = file.as_ptr().align_offset(16);
    writer.write(&mut file[at..at + len]).unwrap();
    file.drain(..at);
    file.truncate(len);
    file
}

/// Copies `bytes` to a 16-byte-aligned buffer and runs `f` on the model.
fn with_model<T>(bytes: &[u8], f: impl FnOnce(Result<Model<'_>, LoadError>) -> T) -> T {
    let mut buf = vec![0u8; bytes.len() + 16];
    let at = buf.as_ptr().align_offset(16);
    buf[at..at + bytes.len()].copy_from_slice(bytes);
    f(Model::from_bytes(&buf[at..at + bytes.len()]))
}

/// `steps` steps under a load that is on for the first `on` of them: the outputs and the
/// final (q, q̇) of both modes.
fn run(model: &Model<'_>, steps: usize, on: usize) -> (Vec<[f32; 3]>, [f32; 4]) {
    let mut words = vec![0.0; model.state_len()];
    let mut state = State::new(model, &mut words).unwrap();
    let mut out = [0.0f32; 3];
    let mut path = Vec::new();
    for k in 0..steps {
        let g = if k < on { [0.0, -30.0, 6.0] } else { [0.0; 3] };
        model
            .step_linear(&mut state, 0.05, Load::uniform(g), &mut out)
            .unwrap();
        path.push(out);
    }
    let (q, v) = (state.q(), &*state.v);
    (path, [q[0], q[1], v[0], v[1]])
}

#[test]
fn the_step_follows_the_formula() {
    let (c, d) = ([0.1f32, 0.3], [2.0f32, 3.0, 0.5, 0.5, 7.0, 0.0]);
    let bytes = asset(c, &d);
    with_model(&bytes, |m| {
        let m = m.unwrap();
        assert_eq!(m.deformation_damping(), &d);
        let mut words = vec![0.0; m.state_len()];
        let mut state = State::new(&m, &mut words).unwrap();
        let mut out = [0.0f32; 3];
        // The reference: each mode's Newmark step with c_j + g_j ρ²/(1 + s_j ρ²) from the
        // step's starting q.
        let mut modes = [ModeState {
            q: 0.0,
            v: 0.0,
            a: 0.0,
        }; 2];
        let (lambda, proj) = ([4.0f32, 90.0], [0.5f32, 0.5]);
        for k in 0..60 {
            let g = if k < 20 { -30.0f32 } else { 0.0 };
            let rho2: f64 = (0..2)
                .map(|j| f64::from(d[3 * j]) * f64::from(modes[j].q).powi(2))
                .sum();
            for j in 0..2 {
                let extra = f64::from(d[3 * j + 1]) * rho2 / (1.0 + f64::from(d[3 * j + 2]) * rho2);
                let cj = (f64::from(c[j]) + extra) as f32;
                modes[j] = newmark::step(modes[j], lambda[j], cj, proj[j] * g, 0.05);
            }
            m.step_linear(&mut state, 0.05, Load::uniform([0.0, g, 0.0]), &mut out)
                .unwrap();
            for (j, mode) in modes.iter().enumerate() {
                assert_eq!(state.q()[j], mode.q, "step {k} mode {j}");
                assert_eq!(state.v[j], mode.v, "step {k} mode {j}");
            }
        }
        // And it damps: the free swing after the load is smaller than without it.
        let plain = asset(c, &[]);
        let (with, _) = run(&m, 200, 20);
        let (without, _) = with_model(&plain, |p| run(&p.unwrap(), 200, 20));
        let late = |p: &[[f32; 3]]| p[100..].iter().map(|x| x[1].abs()).fold(0.0, f32::max);
        assert!(
            late(&with) < 0.5 * late(&without),
            "{} vs {}",
            late(&with),
            late(&without)
        );
    });
}

#[test]
fn zero_gains_step_as_an_asset_without_them() {
    let c = [0.1f32, 0.3];
    let plain = asset(c, &[]);
    let zero = asset(c, &[5.0, 0.0, 1.0, 5.0, 0.0, 0.0]);
    assert!(zero.len() > plain.len());
    let a = with_model(&plain, |m| {
        let m = m.unwrap();
        assert!(m.deformation_damping().is_empty());
        run(&m, 120, 30)
    });
    let b = with_model(&zero, |m| run(&m.unwrap(), 120, 30));
    assert_eq!(a, b);
}

#[test]
fn it_never_adds_energy_even_with_huge_gains() {
    // Undamped modes but for an enormous, unsaturated deformation term, and a pose far past
    // any training range: ρ² is capped, every step finite, the energy never grows.
    let bytes = asset([0.0, 0.0], &[1e4, 1e30, 0.0, 1e4, 3e38, 0.0]);
    with_model(&bytes, |m| {
        let m = m.unwrap();
        let mut words = vec![0.0; m.state_len()];
        let mut state = State::new(&m, &mut words).unwrap();
        let mut out = [0.0f32; 3];
        let energy = |s: &State<'_>| -> f64 {
            (0..2)
                .map(|j| {
                    let (q, v) = (f64::from(s.q()[j]), f64::from(s.v[j]));
                    0.5 * v * v + 0.5 * [4.0, 90.0][j] * q * q
                })
                .sum()
        };
        let load = Load::uniform([0.0, -1e4, 0.0]);
        for _ in 0..5 {
            m.step_linear(&mut state, 0.05, load, &mut out).unwrap();
        }
        let mut last = energy(&state);
        for k in 0..500 {
            m.step_linear(&mut state, 0.05, Load::uniform([0.0; 3]), &mut out)
                .unwrap();
            let e = energy(&state);
            assert!(
                e.is_finite() && e <= last * (1.0 + 1e-6),
                "step {k}: {e} after {last}"
            );
            assert!(out.iter().all(|x| x.is_finite()));
            last = e;
        }
    });
}

#[test]
fn bad_coefficients_do_not_load() {
    let c = [0.1f32, 0.3];
    for (bad, want) in [
        (-1.0f32, LoadError::Negative(Section::DeformationDamping)),
        (f32::NAN, LoadError::NonFinite(Section::DeformationDamping)),
        (
            f32::INFINITY,
            LoadError::NonFinite(Section::DeformationDamping),
        ),
    ] {
        for at in 0..6 {
            let mut d = [1.0f32; 6];
            d[at] = bad;
            let bytes = asset(c, &d);
            with_model(&bytes, |m| assert_eq!(m.unwrap_err(), want, "entry {at}"));
        }
    }
    // The writer checks the length against r.
    let writer = AssetWriter::new(
        ModeSections {
            eigenvalues: &[4.0],
            damping: &[0.1],
            mode_rows: &[0.0, 1.0, 0.0],
            uniform_projection: &[0.0, 0.5, 0.0],
        },
        NodeSections {
            masses: &[0.25],
            rest_positions: &[1.0, 0.0, 0.0],
            node_ids: &[0],
            output_nodes: &[0],
        },
    )
    .deformation_damping(&[1.0, 1.0]);
    assert_eq!(
        writer.encoded_len().unwrap_err(),
        WriteError::Shape(SectionKind::DeformationDamping)
    );
}
