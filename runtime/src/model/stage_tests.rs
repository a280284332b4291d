//! The step's stages called one by one, on ranges and on threads, against `Model::step`.

extern crate std;

use std::vec;
use std::vec::Vec;

use super::tests::{Content, Kind, Placed, prepared};
use super::*;
use crate::{Load, StepError};

/// Every combination the features compiled allow: with and without warping, without a
/// network and with each weight kind compiled, at every Φ precision.
fn configurations() -> Vec<Vec<u8>> {
    let mut nets = vec![None];
    if cfg!(feature = "net-f32") {
        nets.push(Some(Kind::F32));
    }
    if cfg!(feature = "net-i16") {
        nets.push(Some(Kind::I16));
    }
    if cfg!(feature = "net-i8") {
        nets.push(Some(Kind::I8));
    }
    let warps: &[bool] = if cfg!(feature = "warping") {
        &[false, true]
    } else {
        &[false]
    };
    let mut files = Vec::new();
    for (i, &net) in nets.iter().enumerate() {
        for &warping in warps {
            let c = Content::new(90 + i as u64, warping, net);
            for precision in [PhiPrecision::F32, PhiPrecision::F16, PhiPrecision::I16] {
                files.push(c.v1_as(precision));
            }
        }
    }
    files
}

/// The load of step `k`: a turning uniform field, with per-node forces on every third step.
fn load_of<'f>(k: usize, forces: &'f [Real]) -> Load<'f> {
    let g = [0.5 * (k % 5) as Real - 1.0, -9.81, 0.3 * (k % 3) as Real];
    if k.is_multiple_of(3) {
        Load::uniform(g).with_forces(forces)
    } else {
        Load::uniform(g)
    }
}

/// The stages in order, the stage-3 calls split over `ranges` of the output nodes and
/// `stored_ranges` of the stored nodes.
fn staged_step(
    m: &Model<'_>,
    s: &mut State<'_>,
    load: &Load<'_>,
    ranges: &[core::ops::Range<usize>],
    stored_ranges: &[core::ops::Range<usize>],
    out: &mut [Real],
) -> Result<(), StepError> {
    let mut force = vec![0.0; m.mode_count()];
    m.project(s, load, &mut force)?;
    m.integrate(s, 0.01, &force)?;
    let (row_q, mut u) = s.reconstruct_parts();
    if !u.is_empty() {
        for nodes in stored_ranges {
            let (chunk, rest) = core::mem::take(&mut u).split_at_mut(3 * nodes.len());
            m.reconstruct(row_q, nodes.clone(), chunk)?;
            u = rest;
        }
    }
    let mut out = out;
    for nodes in ranges {
        let (chunk, rest) = core::mem::take(&mut out).split_at_mut(3 * nodes.len());
        m.reconstruct_correct(s, nodes.clone(), chunk)?;
        out = rest;
    }
    Ok(())
}

/// `Model::step` is its stages in order: calling them one by one, with stage 3 split over
/// uneven ranges, gives the same state and output bit for bit, at every Φ precision, with
/// and without warping and a network.
#[test]
fn the_stages_in_order_are_the_step_bit_for_bit() {
    for file in configurations() {
        let placed = Placed::new(&file, 0);
        let m = Model::from_bytes(placed.bytes()).unwrap();
        let p = prepared(&m);
        let (mut w1, mut w2) = (vec![0.0; m.state_len()], vec![0.0; m.state_len()]);
        let mut whole = State::new(&m, &p, &mut w1).unwrap();
        let mut staged = State::new(&m, &p, &mut w2).unwrap();
        let (o, n) = (m.output_node_count(), m.stored_node_count());
        let ranges = [0..3, 3..3, 3..o];
        let stored = [0..n / 3, n / 3..n];
        let forces: Vec<Real> = (0..m.force_len())
            .map(|i| 0.01 * (i as Real).sin())
            .collect();
        let (mut a, mut b) = (vec![0.0; m.output_len()], vec![0.0; m.output_len()]);
        for k in 0..30 {
            let load = load_of(k, &forces);
            m.step(&mut whole, 0.01, load, &mut a).unwrap();
            staged_step(&m, &mut staged, &load, &ranges, &stored, &mut b).unwrap();
            assert_eq!(
                a.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                b.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                "step {k}, warping {}, network {}",
                m.uses_warping(),
                m.has_net()
            );
            assert_eq!(whole.q(), staged.q());
            assert_eq!(whole.velocities(), staged.velocities());
        }
        assert!(a.iter().any(|x| *x != 0.0));
    }
}

/// An engine's job system: stage 3 split into k disjoint ranges on k threads (the stored ũ
/// first, then the output) gives the output of one call, bit for bit.
#[test]
fn disjoint_ranges_on_threads_match_one_call() {
    for file in configurations() {
        let placed = Placed::new(&file, 0);
        let m = Model::from_bytes(placed.bytes()).unwrap();
        let p = prepared(&m);
        let mut words = vec![0.0; m.state_len()];
        let mut s = State::new(&m, &p, &mut words).unwrap();
        let forces = vec![0.02; m.force_len()];
        let mut one = vec![0.0; m.output_len()];
        for k in 0..5 {
            m.step(&mut s, 0.01, load_of(k, &forces), &mut one).unwrap();
        }
        let mut force = vec![0.0; m.mode_count()];
        let load = load_of(7, &forces);
        m.project(&mut s, &load, &mut force).unwrap();
        m.integrate(&mut s, 0.01, &force).unwrap();
        let n = m.stored_node_count();
        let (row_q, u) = s.reconstruct_parts();
        if !u.is_empty() {
            let row_q = row_q.to_vec();
            let cuts = [0, n / 4, n / 2, n];
            let mut chunks = Vec::new();
            let mut rest = u;
            for w in cuts.windows(2) {
                let (c, r) = rest.split_at_mut(3 * (w[1] - w[0]));
                chunks.push((w[0]..w[1], c));
                rest = r;
            }
            std::thread::scope(|sc| {
                for (nodes, chunk) in chunks {
                    let (m, row_q) = (&m, &row_q);
                    sc.spawn(move || m.reconstruct(row_q, nodes, chunk).unwrap());
                }
            });
        }
        let o = m.output_node_count();
        m.reconstruct_correct(&s, 0..o, &mut one).unwrap();
        let mut split = vec![Real::NAN; m.output_len()];
        let cuts = [0, 1, 6, o];
        std::thread::scope(|sc| {
            let mut rest = &mut split[..];
            for w in cuts.windows(2) {
                let (chunk, r) = rest.split_at_mut(3 * (w[1] - w[0]));
                rest = r;
                let (m, s) = (&m, &s);
                sc.spawn(move || m.reconstruct_correct(s, w[0]..w[1], chunk).unwrap());
            }
        });
        assert_eq!(
            one.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            split.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        );
    }
}

/// A reversed or out-of-bounds range, or a slice of the wrong length, is refused before
/// anything is written; so is a modal force of the wrong length.
#[test]
fn bad_ranges_and_lengths_are_refused_untouched() {
    let file = configurations().pop().unwrap();
    let placed = Placed::new(&file, 0);
    let m = Model::from_bytes(placed.bytes()).unwrap();
    let p = prepared(&m);
    let mut words = vec![0.0; m.state_len()];
    let mut s = State::new(&m, &p, &mut words).unwrap();
    let (o, n, r) = (m.output_node_count(), m.stored_node_count(), m.mode_count());
    let mut out = vec![7.0; 3 * o];
    #[allow(clippy::reversed_empty_ranges)]
    let reversed = 5..2;
    for (nodes, len) in [(reversed, 0), (0..o + 1, 3 * (o + 1)), (0..o, 3 * o - 3)] {
        let got = m.reconstruct_correct(&s, nodes, &mut out[..len.min(3 * o)]);
        assert_eq!(got, Err(StepError::NodeRange));
    }
    assert!(out.iter().all(|x| *x == 7.0));
    let row_q = vec![0.0; r];
    let mut u = vec![7.0; 3 * n];
    assert_eq!(
        m.reconstruct(&row_q, 0..n + 1, &mut u),
        Err(StepError::NodeRange)
    );
    assert_eq!(
        m.reconstruct(&row_q[..r - 1], 0..n, &mut u),
        Err(StepError::ForceModes)
    );
    assert!(u.iter().all(|x| *x == 7.0));
    let mut force = vec![7.0; r + 1];
    let load = Load::uniform([0.0, -9.81, 0.0]);
    assert_eq!(
        m.project(&mut s, &load, &mut force),
        Err(StepError::ForceModes)
    );
    assert!(force.iter().all(|x| *x == 7.0));
    let q0 = s.q().to_vec();
    assert_eq!(
        m.integrate(&mut s, 0.01, &force),
        Err(StepError::ForceModes)
    );
    assert_eq!(
        m.integrate(&mut s, 0.0, &force[..r]),
        Err(StepError::BadTimeStep)
    );
    assert_eq!(s.q(), &q0[..]);
}

/// A `Prepared` is its model's: another model's, words too short, or words it did not write
/// are refused with a typed error, and nothing is written.
#[test]
fn a_prepared_model_is_checked() {
    let c = Content::new(
        97,
        cfg!(feature = "warping"),
        cfg!(feature = "net-f32").then_some(Kind::F32),
    );
    let other = Content::new(98, false, None);
    let (pa, pb) = (Placed::new(&c.v1(), 0), Placed::new(&other.v1(), 0));
    let (ma, mb) = (
        Model::from_bytes(pa.bytes()).unwrap(),
        Model::from_bytes(pb.bytes()).unwrap(),
    );
    let mut short = vec![7.0; ma.prepared_len() - 1];
    assert_eq!(
        Prepared::new(&ma, &mut short).unwrap_err(),
        LoadError::StorageTooSmall
    );
    assert!(short.iter().all(|x| *x == 7.0));
    let mut shared = vec![0.0; ma.prepared_len()];
    assert_eq!(
        Prepared::attach(&ma, &shared).unwrap_err(),
        LoadError::WrongPrepared
    );
    let mut words = vec![7.0; mb.state_len().max(ma.state_len())];
    let mut o1 = vec![0.0; ma.output_len()];
    {
        let pa_prep = Prepared::new(&ma, &mut shared).unwrap();
        assert_eq!(pa_prep.model_crc(), ma.crc());
        assert_eq!(
            State::new(&mb, &pa_prep, &mut words).unwrap_err(),
            LoadError::WrongPrepared
        );
        assert!(words.iter().all(|x| *x == 7.0));
        let mut s1 = State::new(&ma, &pa_prep, &mut words).unwrap();
        for _ in 0..10 {
            ma.step(&mut s1, 0.01, Load::uniform([0.0, -9.81, 0.0]), &mut o1)
                .unwrap();
        }
    }
    assert_eq!(
        Prepared::attach(&mb, &shared).unwrap_err(),
        LoadError::WrongPrepared
    );
    // A state made with the re-attached words steps like one made with the original view.
    let again = Prepared::attach(&ma, &shared).unwrap();
    let mut w2 = vec![0.0; ma.state_len()];
    let mut s2 = State::new(&ma, &again, &mut w2).unwrap();
    let mut o2 = vec![0.0; ma.output_len()];
    for _ in 0..10 {
        ma.step(&mut s2, 0.01, Load::uniform([0.0, -9.81, 0.0]), &mut o2)
            .unwrap();
    }
    assert_eq!(o1, o2);
}

/// Stage 1 split over stored-node ranges on threads, the partials summed and combined: the
/// modal force of `Model::project` up to the sum's rounding order, and the same state after
/// the step; a reversed range is refused.
#[test]
fn the_projection_split_over_ranges_is_the_projection() {
    for file in configurations() {
        let placed = Placed::new(&file, 0);
        let m = Model::from_bytes(placed.bytes()).unwrap();
        let p = prepared(&m);
        let mut words = vec![0.0; m.state_len()];
        let mut s = State::new(&m, &p, &mut words).unwrap();
        let forces: Vec<Real> = (0..m.force_len())
            .map(|i| 0.03 * (i as Real).cos())
            .collect();
        let mut out = vec![0.0; m.output_len()];
        for k in 0..6 {
            m.step(&mut s, 0.01, load_of(k, &forces), &mut out).unwrap();
        }
        let (n, r) = (m.stored_node_count(), m.mode_count());
        for k in [0, 1] {
            let load = load_of(k, &forces);
            let mut whole = vec![0.0; r];
            m.project(&mut s, &load, &mut whole).unwrap();
            let cuts = [0, n / 3, n / 2, n];
            let mut partials = vec![vec![Real::NAN; r]; 3];
            std::thread::scope(|sc| {
                for (w, part) in cuts.windows(2).zip(partials.iter_mut()) {
                    let (m, s, load) = (&m, &s, &load);
                    sc.spawn(move || m.project_range(s, load, w[0]..w[1], part).unwrap());
                }
            });
            let mut force = vec![0.0; r];
            for part in &partials {
                force.iter_mut().zip(part).for_each(|(f, x)| *f += x);
            }
            m.project_combine(&mut s, &load, &mut force).unwrap();
            let scale = whole.iter().fold(0.0 as Real, |a, x| a.max(x.abs()));
            assert!(scale > 0.0);
            for (a, b) in whole.iter().zip(&force) {
                assert!((a - b).abs() <= 1e-5 * scale, "{a} vs {b} (max {scale})");
            }
        }
        #[allow(clippy::reversed_empty_ranges)]
        let reversed = 3..1;
        let mut part = vec![7.0; r];
        let load = load_of(0, &forces);
        assert_eq!(
            m.project_range(&s, &load, reversed, &mut part),
            Err(StepError::NodeRange)
        );
        assert_eq!(
            m.project_range(&s, &load, 0..n + 1, &mut part),
            Err(StepError::NodeRange)
        );
        assert!(part.iter().all(|x| *x == 7.0));
    }
}
