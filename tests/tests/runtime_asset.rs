//! Host writer → `.dwa` bytes → runtime load: every array survives (to f32), and every kind of
//! corruption is rejected with a `LoadError`, never a panic.

mod runtime_support;

use deepwarp_learn::asset::Damping;
use deepwarp_runtime::asset::{Header, PREAMBLE_LEN, Section, preamble};
use deepwarp_runtime::{Load, LoadError, Scene, inspect};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use runtime_support::{all, storage, system};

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

fn load(bytes: &[u8]) -> Result<(), LoadError> {
    // Generous storage, so failures are the asset's and not the buffer's.
    let mut reals = vec![0.0f32; 4096];
    let mut indices = vec![0u32; 1024];
    Scene::load(bytes, &mut reals, &mut indices).map(|_| ())
}

/// Where the arrays start: preamble + encoded header.
fn arrays_start(bytes: &[u8]) -> usize {
    let header = inspect(bytes).unwrap().header;
    let mut buf = [0u8; Header::MAX_ENCODED_LEN];
    PREAMBLE_LEN + header.encode(&mut buf).unwrap().len()
}

/// Recomputes length and CRC so a payload edit reaches the checks behind the checksum.
fn reseal(bytes: &mut [u8]) {
    let pre = preamble(&bytes[PREAMBLE_LEN..]).unwrap();
    bytes[..PREAMBLE_LEN].copy_from_slice(&pre);
}

#[test]
fn round_trip_reproduces_every_array() {
    let (sys, bytes) = sample();
    let (mut reals, mut indices) = storage(&bytes);
    let scene = Scene::load(&bytes, &mut reals, &mut indices).unwrap();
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
    let st = scene.stencil().unwrap();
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
    // Storage requirement is exact: one word less of either kind is refused.
    let need = deepwarp_runtime::required_storage(&bytes).unwrap();
    assert_eq!(need.bytes(), 4 * (reals.len() + indices.len()));
    let mut r2 = vec![0.0f32; need.reals - 1];
    let mut i2 = vec![0u32; need.indices];
    assert_eq!(
        Scene::load(&bytes, &mut r2, &mut i2).unwrap_err(),
        LoadError::StorageTooSmall
    );
    let mut r3 = vec![0.0f32; need.reals];
    let mut i3 = vec![0u32; need.indices - 1];
    assert_eq!(
        Scene::load(&bytes, &mut r3, &mut i3).unwrap_err(),
        LoadError::StorageTooSmall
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
    // Even with length and CRC updated to cover the extra byte, the counts do not.
    reseal(&mut long);
    assert_eq!(load(&long), Err(LoadError::TrailingBytes));
    // And a truncated payload that is resealed is short of what the counts need.
    let mut short = bytes[..bytes.len() - 4].to_vec();
    reseal(&mut short);
    assert_eq!(load(&short), Err(LoadError::Truncated));
}

#[test]
fn bad_header_counts_are_rejected() {
    let (_, bytes) = sample();
    let header = inspect(&bytes).unwrap().header;
    let body = &bytes[arrays_start(&bytes)..];
    let with = |h: Header| {
        let mut buf = [0u8; Header::MAX_ENCODED_LEN];
        let mut payload = h.encode(&mut buf).unwrap().to_vec();
        payload.extend_from_slice(body);
        let mut out = preamble(&payload).unwrap().to_vec();
        out.extend_from_slice(&payload);
        load(&out)
    };
    assert_eq!(with(header), Ok(()));
    type Edit = (&'static str, fn(&mut Header));
    let edits: [Edit; 8] = [
        ("modes+1", |h| h.modes += 1),
        ("modes-1", |h| h.modes -= 1),
        ("modes=0", |h| h.modes = 0),
        ("stored=0", |h| h.stored_nodes = 0),
        ("output+1", |h| h.output_nodes += 1),
        ("entries+1", |h| h.stencil_entries += 1),
        ("huge", |h| h.stored_nodes = u32::MAX),
        ("no stencil but warping", |h| h.flags &= !1),
    ];
    for (name, edit) in edits {
        let mut h = header;
        edit(&mut h);
        assert!(with(h).is_err(), "{name} accepted");
    }
    let mut h = header;
    h.flags |= 1 << 7;
    assert_eq!(with(h), Err(LoadError::UnsupportedFlags(1 << 7)));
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
    assert_eq!(load(&[]), Err(LoadError::Truncated));
}

#[test]
fn resealed_bad_values_are_rejected_by_their_own_checks() {
    let (sys, bytes) = sample();
    let info = inspect(&bytes).unwrap();
    let ns = info.header.stored_nodes as usize;
    let e = info.header.stencil_entries as usize;
    let start = arrays_start(&bytes);
    // Word offsets of each section (floats, then indices), as in the asset docs.
    let lam = 0;
    let damp = lam + R;
    let phi = damp + R;
    let mass = phi + 3 * ns * R + 3 * R;
    let weights = mass + ns + 3 * ns;
    let ids = weights + 3 * e;
    let outputs = ids + ns;
    let offsets = outputs + 3;
    let neighbours = offsets + ns + 1;
    assert_eq!(start + 4 * (neighbours + e), bytes.len());
    let poke = |word: usize, value: [u8; 4]| {
        let mut b = bytes.clone();
        b[start + 4 * word..start + 4 * word + 4].copy_from_slice(&value);
        reseal(&mut b);
        load(&b)
    };
    let nan = f32::NAN.to_le_bytes();
    assert_eq!(
        poke(phi + 7, nan),
        Err(LoadError::NonFinite(Section::ModeRows))
    );
    assert_eq!(
        poke(lam, f32::INFINITY.to_le_bytes()),
        Err(LoadError::NonFinite(Section::Eigenvalues))
    );
    assert_eq!(
        poke(weights + 1, nan),
        Err(LoadError::NonFinite(Section::StencilWeights))
    );
    assert_eq!(poke(mass, nan), Err(LoadError::NonFinite(Section::Masses)));
    assert_eq!(
        poke(lam + 1, (-1.0f32).to_le_bytes()),
        Err(LoadError::Negative(Section::Eigenvalues))
    );
    assert_eq!(
        poke(damp, (-1.0f32).to_le_bytes()),
        Err(LoadError::Negative(Section::Damping))
    );
    assert_eq!(
        poke(mass + 2, (-1.0f32).to_le_bytes()),
        Err(LoadError::Negative(Section::Masses))
    );
    // Finite entries whose row sum overflows f32 would let Φ q overflow.
    let mut b = bytes.clone();
    for j in 0..R {
        let at = start + 4 * (phi + j);
        b[at..at + 4].copy_from_slice(&f32::MAX.to_le_bytes());
    }
    reseal(&mut b);
    assert_eq!(load(&b), Err(LoadError::NonFinite(Section::ModeRows)));
    let n = (ns as u32).to_le_bytes();
    assert_eq!(
        poke(outputs + 1, n),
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
        poke(offsets + 2, 0u32.to_le_bytes()),
        Err(LoadError::BadStencil)
    );
    assert_eq!(
        poke(offsets + ns, (e as u32 + 1).to_le_bytes()),
        Err(LoadError::BadStencil)
    );
    // The node id array is opaque: any value loads.
    assert_eq!(poke(ids, u32::MAX.to_le_bytes()), Ok(()));
    let _ = sys;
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
            let at = rng.random_range(PREAMBLE_LEN..b.len());
            b[at] = rng.random();
        }
        if rng.random_bool(0.1) {
            let cut = rng.random_range(PREAMBLE_LEN..b.len());
            b.truncate(cut);
        }
        reseal(&mut b);
        let mut reals = vec![0.0f32; 4096];
        let mut indices = vec![0u32; 1024];
        match Scene::load(&b, &mut reals, &mut indices) {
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
