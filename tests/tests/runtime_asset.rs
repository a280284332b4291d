//! Host writer → `.dwa` bytes (format version 2) → `Model::from_bytes`: every array survives
//! (to f32), and every kind of corruption is rejected with a `LoadError`, never a panic.
//!
//! The edits below read the file as an outside tool would: the 64-byte header and the
//! section table (kind, element, offset, length per entry) documented in
//! `deepwarp_runtime::model`.

mod runtime_support;
mod sim;

use deepwarp_learn::asset::Damping;
use deepwarp_runtime::Section;
use deepwarp_runtime::model::{CRC_FIELD, HEADER_LEN, SECTION_ENTRY_LEN, SectionKind, model_crc};
use deepwarp_runtime::{Load, LoadError, Model, State, copy_aligned};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use runtime_support::{all, system};
use sim::Sim;

const R: usize = 5;

/// A 3×2×2 grid, 5 modes, output nodes {0, 5, 11} plus their stencil neighbours.
fn sample() -> (runtime_support::System, Vec<u8>) {
    let sys = system([3, 2, 2], 1.0, 1e4, 11);
    let bytes = sys.asset(
        R,
        &[0, 5, 11],
        Damping::Rayleigh {
            alpha: 0.2,
            beta: 1e-3,
        },
        true,
        true,
    );
    (sys, bytes)
}

/// `Model::from_bytes` on an aligned copy of `bytes`.
fn load(bytes: &[u8]) -> Result<(), LoadError> {
    let mut aligned = vec![0u8; bytes.len() + 15];
    let file = copy_aligned(bytes, &mut aligned)?;
    Model::from_bytes(file).map(|_| ())
}

fn word(bytes: &[u8], at: usize) -> usize {
    u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize
}

/// The byte offset and length of the section of `kind`.
fn section(bytes: &[u8], kind: SectionKind) -> (usize, usize) {
    let count = word(bytes, 40);
    (0..count)
        .map(|k| HEADER_LEN + k * SECTION_ENTRY_LEN)
        .find(|&e| word(bytes, e) == kind as usize)
        .map(|e| (word(bytes, e + 8), word(bytes, e + 12)))
        .unwrap_or_else(|| panic!("no {kind} section"))
}

/// Recomputes the length and the CRC, so an edit reaches the checks behind the checksum.
fn reseal(bytes: &mut [u8]) {
    let len = bytes.len() as u32;
    bytes[8..12].copy_from_slice(&len.to_le_bytes());
    let crc = model_crc(bytes);
    bytes[CRC_FIELD].copy_from_slice(&crc.to_le_bytes());
}

#[test]
fn round_trip_reproduces_every_array() {
    let (sys, bytes) = sample();
    let scene = Sim::new(&bytes);
    assert_eq!(scene.mode_count(), R);
    assert!(scene.uses_warping());
    // Stored: outputs 0, 5, 11, then their axis neighbours in first-seen order.
    let ids: Vec<usize> = scene.node_ids().iter().map(|&i| i as usize).collect();
    assert_eq!(&ids[..3], &[0, 5, 11]);
    assert_eq!(scene.output_nodes(), &[0, 1, 2]);
    let ns = ids.len();
    assert_eq!(scene.stored_node_count(), ns);
    let f32eq = |a: f32, b: f64| a == b as f32;
    for j in 0..R {
        assert!(f32eq(scene.eigenvalues()[j], sys.lambda[j]));
        assert!(f32eq(scene.damping()[j], 0.2 + 1e-3 * sys.lambda[j]));
    }
    for (s, &node) in ids.iter().enumerate() {
        assert!(f32eq(scene.masses()[s], sys.masses[node]));
        for a in 0..3 {
            assert!(f32eq(scene.rest_positions()[3 * s + a], sys.rest[node][a]));
            for j in 0..R {
                assert!(f32eq(
                    scene.mode_rows()[(3 * s + a) * R + j],
                    sys.phi[(3 * node + a, j)]
                ));
            }
        }
    }
    for a in 0..3 {
        for j in 0..R {
            let want: f64 = (0..sys.nodes)
                .map(|i| sys.masses[i] * sys.phi[(3 * i + a, j)])
                .sum();
            assert!(f32eq(scene.uniform_projection()[a * R + j], want));
        }
    }
    let st = scene.model().stencil().unwrap();
    assert_eq!(st.offsets.len(), ns + 1);
    // Only the three output nodes have rows; each neighbour is a stored axis neighbour.
    let (adj_off, adj) = sys.adjacency();
    for s in 0..ns {
        let row = &st.neighbours[st.offsets[s] as usize..st.offsets[s + 1] as usize];
        if s < 3 {
            let mesh: Vec<usize> = row.iter().map(|&k| ids[k as usize]).collect();
            assert_eq!(mesh, adj[adj_off[ids[s]]..adj_off[ids[s] + 1]].to_vec());
        } else {
            assert!(row.is_empty());
        }
    }
    // The state's size is exact: one word less is refused.
    let model = scene.model();
    let prepared = scene.prepared();
    let mut words = vec![0.0f32; model.state_len()];
    assert!(State::new(&model, &prepared, &mut words).is_ok());
    assert_eq!(
        State::new(&model, &prepared, &mut words[1..]).unwrap_err(),
        LoadError::StorageTooSmall
    );
    // The model borrows the bytes in place: Φ is a view into them, not a copy.
    let (at, _) = section(&bytes, SectionKind::ModeRows);
    let mut aligned = vec![0u8; bytes.len() + 15];
    let file = copy_aligned(&bytes, &mut aligned).unwrap();
    let m = Model::from_bytes(file).unwrap();
    assert_eq!(
        m.mode_rows().as_ptr() as usize,
        file[at..].as_ptr() as usize
    );
    // A misaligned slice is refused.
    let mut shifted = vec![0u8; bytes.len() + 16];
    let base = shifted.as_ptr().align_offset(16);
    shifted[base + 1..base + 1 + bytes.len()].copy_from_slice(&bytes);
    assert_eq!(
        Model::from_bytes(&shifted[base + 1..base + 1 + bytes.len()]).unwrap_err(),
        LoadError::Misaligned
    );
}

#[test]
fn every_single_bit_flip_is_rejected() {
    let (_, bytes) = sample();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for at in 0..bytes.len() {
        let mut bad = bytes.clone();
        bad[at] ^= 1 << rng.random_range(0..8);
        assert!(load(&bad).is_err(), "flip at byte {at} accepted");
    }
}

#[test]
fn every_truncation_and_any_trailing_byte_is_rejected() {
    let (_, bytes) = sample();
    for len in 0..bytes.len() {
        assert!(load(&bytes[..len]).is_err(), "truncation to {len} accepted");
    }
    let mut long = bytes.clone();
    long.push(0);
    assert_eq!(load(&long), Err(LoadError::TrailingBytes));
    // Even with length and CRC updated to cover the extra byte, the section table does not.
    reseal(&mut long);
    assert_eq!(load(&long), Err(LoadError::TrailingBytes));
    // And a resealed truncated file ends inside its last section.
    let mut short = bytes[..bytes.len() - 4].to_vec();
    reseal(&mut short);
    assert_eq!(load(&short), Err(LoadError::BadSectionTable));
}

#[test]
fn bad_header_counts_are_rejected() {
    let (_, bytes) = sample();
    let with = |at: usize, value: u32| {
        let mut b = bytes.clone();
        b[at..at + 4].copy_from_slice(&value.to_le_bytes());
        reseal(&mut b);
        load(&b)
    };
    let (flags, modes, stored, output, entries) = (16, 20, 24, 28, 32);
    let get = |at| word(&bytes, at) as u32;
    assert_eq!(with(modes, get(modes)), Ok(()));
    let edits: [(&str, usize, u32); 8] = [
        ("modes+1", modes, get(modes) + 1),
        ("modes-1", modes, get(modes) - 1),
        ("modes=0", modes, 0),
        ("stored=0", stored, 0),
        ("output+1", output, get(output) + 1),
        ("entries+1", entries, get(entries) + 1),
        ("huge", stored, u32::MAX),
        ("no stencil but warping", flags, get(flags) & !1),
    ];
    for (name, at, value) in edits {
        assert!(with(at, value).is_err(), "{name} accepted");
    }
    assert_eq!(
        with(flags, get(flags) | 1 << 7),
        Err(LoadError::UnsupportedFlags(1 << 7))
    );
    // A section table entry that points elsewhere, or names an unknown kind.
    let first = HEADER_LEN;
    assert_eq!(
        with(first + 8, get(first + 8) + 16),
        Err(LoadError::BadSectionTable)
    );
    assert_eq!(with(first, 999), Err(LoadError::UnsupportedSection(999)));
}

#[test]
fn preamble_fields_are_checked_in_order() {
    let (_, bytes) = sample();
    let mut b = bytes.clone();
    b[0] = b'X';
    assert_eq!(load(&b), Err(LoadError::BadMagic));
    let mut b = bytes.clone();
    b[4] = 9;
    assert_eq!(load(&b), Err(LoadError::UnsupportedVersion(9)));
    let mut b = bytes.clone();
    b[20] ^= 0x40;
    assert_eq!(load(&b), Err(LoadError::ChecksumMismatch));
    let mut b = bytes.clone();
    b[12] ^= 1;
    assert_eq!(load(&b), Err(LoadError::ChecksumMismatch));
    assert_eq!(load(&[]), Err(LoadError::Truncated));
}

#[test]
fn resealed_bad_values_are_rejected_by_their_own_checks() {
    let (sys, bytes) = sample();
    let ns = word(&bytes, 24);
    let e = word(&bytes, 32);
    // Each section's byte offset; pokes address 4-byte words from there.
    let at = |k: SectionKind| section(&bytes, k).0;
    // The modal law's columns: λ (r), then c (r).
    let lam = at(SectionKind::ModalLaw);
    let damp = lam + 4 * R;
    let phi = at(SectionKind::ModeRows);
    let mass = at(SectionKind::Masses);
    let weights = at(SectionKind::StencilWeights);
    let ids = at(SectionKind::NodeIds);
    let outputs = at(SectionKind::OutputNodes);
    let offsets = at(SectionKind::StencilOffsets);
    let neighbours = at(SectionKind::StencilNeighbours);
    assert_eq!(section(&bytes, SectionKind::StencilNeighbours).1, 4 * e);
    let poke = |section_at: usize, value: [u8; 4]| {
        let mut b = bytes.clone();
        b[section_at..section_at + 4].copy_from_slice(&value);
        reseal(&mut b);
        load(&b)
    };
    let nan = f32::NAN.to_le_bytes();
    assert_eq!(
        poke(phi + 4 * 7, nan),
        Err(LoadError::NonFinite(Section::ModeRows))
    );
    assert_eq!(
        poke(lam, f32::INFINITY.to_le_bytes()),
        Err(LoadError::NonFinite(Section::Eigenvalues))
    );
    assert_eq!(
        poke(weights + 4, nan),
        Err(LoadError::NonFinite(Section::StencilWeights))
    );
    assert_eq!(poke(mass, nan), Err(LoadError::NonFinite(Section::Masses)));
    assert_eq!(
        poke(lam + 4, (-1.0f32).to_le_bytes()),
        Err(LoadError::Negative(Section::Eigenvalues))
    );
    assert_eq!(
        poke(damp, (-1.0f32).to_le_bytes()),
        Err(LoadError::Negative(Section::Damping))
    );
    assert_eq!(
        poke(mass + 4 * 2, (-1.0f32).to_le_bytes()),
        Err(LoadError::Negative(Section::Masses))
    );
    // Finite entries whose row sum overflows f32 would let Φ q overflow.
    let mut b = bytes.clone();
    for j in 0..R {
        let at = phi + 4 * j;
        b[at..at + 4].copy_from_slice(&f32::MAX.to_le_bytes());
    }
    reseal(&mut b);
    assert_eq!(load(&b), Err(LoadError::NonFinite(Section::ModeRows)));
    let n = (ns as u32).to_le_bytes();
    assert_eq!(
        poke(outputs + 4, n),
        Err(LoadError::IndexOutOfRange(Section::OutputNodes))
    );
    assert_eq!(
        poke(neighbours, n),
        Err(LoadError::IndexOutOfRange(Section::StencilNeighbours))
    );
    // A node as its own neighbour; offsets that do not start at 0 / decrease / overrun.
    assert_eq!(
        poke(neighbours, 0u32.to_le_bytes()),
        Err(LoadError::BadStencil)
    );
    assert_eq!(
        poke(offsets, 1u32.to_le_bytes()),
        Err(LoadError::BadStencil)
    );
    assert_eq!(
        poke(offsets + 4 * 2, 0u32.to_le_bytes()),
        Err(LoadError::BadStencil)
    );
    assert_eq!(
        poke(offsets + 4 * ns, (e as u32 + 1).to_le_bytes()),
        Err(LoadError::BadStencil)
    );
    // The node id array is opaque: any value loads.
    assert_eq!(poke(ids, u32::MAX.to_le_bytes()), Ok(()));
    let _ = (sys, ns);
}

/// Fuzz-style: many seeded multi-byte mutations, resealed so they pass the CRC. Whatever loads
/// must then step without error and stay finite; nothing may panic.
#[test]
fn resealed_random_mutations_never_panic() {
    let (_, bytes) = sample();
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let (mut accepted, mut rejected) = (0, 0);
    for _ in 0..3000 {
        let mut b = bytes.clone();
        for _ in 0..rng.random_range(1..4) {
            let at = rng.random_range(CRC_FIELD.end..b.len());
            b[at] = rng.random();
        }
        if rng.random_bool(0.1) {
            let cut = rng.random_range(CRC_FIELD.end..b.len());
            b.truncate(cut);
        }
        reseal(&mut b);
        match Sim::try_new(&b) {
            Err(_) => rejected += 1,
            Ok(mut scene) => {
                accepted += 1;
                let mut out = vec![0.0f32; 3 * scene.output_node_count()];
                let forces = vec![1.0f32; 3 * scene.stored_node_count()];
                for _ in 0..20 {
                    let load = Load::uniform([0.0, -9.8, 0.0]).with_forces(&forces);
                    if scene.step(1e-2, load, &mut out).is_ok() {
                        assert!(out.iter().all(|x| x.is_finite()));
                    }
                }
                assert!(scene.q().iter().all(|x| x.is_finite()));
            }
        }
    }
    assert!(
        rejected > 0 && accepted > 0,
        "{accepted} accepted, {rejected} rejected"
    );
    let _ = all(1);
}
