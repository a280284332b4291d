use std::sync::OnceLock;

use deepwarp_fem::progress::Silent;
use deepwarp_runtime::crc32;
use deepwarp_runtime::net::{ForwardError, Net, NetSection, required_storage};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::*;
use crate::train::tests::synthetic_set;
use crate::train::{TrainConfig, fine_tune_quantized, train};

/// One network trained on the smooth synthetic function, shared by the tests.
fn trained() -> &'static Mlp {
    static NET: OnceLock<Mlp> = OnceLock::new();
    NET.get_or_init(|| {
        let cfg = TrainConfig {
            epochs: 4,
            batch_size: 128,
            seed: 11,
            ..TrainConfig::default()
        };
        train(
            &synthetic_set(8000, 21),
            &synthetic_set(500, 22),
            &cfg,
            &Silent,
        )
        .unwrap()
        .0
    })
}

fn bytes_of(kind: WeightKind) -> Vec<u8> {
    NetFile::from_mlp(trained(), kind, MaterialTag::NeoHookean)
        .unwrap()
        .to_bytes()
        .unwrap()
}

/// Loads `bytes` into freshly sized storage and runs `f` on the runtime's net.
fn with_runtime<R>(bytes: &[u8], f: impl FnOnce(&Net<'_>) -> R) -> Result<R, NetError> {
    let need = required_storage(bytes)?;
    let mut reals = vec![0.0f32; need.reals];
    let mut i16s = vec![0i16; need.i16s];
    let mut i8s = vec![0i8; need.i8s];
    let net = Net::load(bytes, &mut reals, &mut i16s, &mut i8s)?;
    Ok(f(&net))
}

fn load_err(bytes: &[u8]) -> NetError {
    let need = required_storage(bytes).unwrap_or(rt::NetStorage {
        reals: 4096,
        i16s: 4096,
        i8s: 4096,
    });
    let mut reals = vec![0.0f32; need.reals];
    let mut i16s = vec![0i16; need.i16s];
    let mut i8s = vec![0i8; need.i8s];
    Net::load(bytes, &mut reals, &mut i16s, &mut i8s).unwrap_err()
}

/// Random features around and beyond the training range [−1, 1]⁸.
fn inputs(n: usize, seed: u64, spread: f32) -> Vec<[f32; INPUTS]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| std::array::from_fn(|_| rng.random_range(-spread..spread)))
        .collect()
}

fn max_abs(a: &[f64; 3], b: &[f32; 3]) -> f64 {
    (0..3)
        .map(|c| (a[c] - f64::from(b[c])).abs())
        .fold(0.0, f64::max)
}

fn inf_norm(a: &[f64; 3]) -> f64 {
    a.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

#[test]
fn bytes_round_trip_for_every_kind() {
    for kind in [WeightKind::F32, WeightKind::I16, WeightKind::I8] {
        let mut file = NetFile::from_mlp(trained(), kind, MaterialTag::Stvk).unwrap();
        file.metadata = br#"{"seed":11}"#.to_vec();
        let bytes = file.to_bytes().unwrap();
        assert_eq!(&bytes[..4], b"DWN\0");
        let back = NetFile::from_bytes(&bytes).unwrap();
        assert_eq!(back, file);
        assert_eq!(back.kind(), kind);
        assert_eq!(back.sizes(), vec![8, 16, 16, 3]);
        with_runtime(&bytes, |net| {
            assert_eq!(net.kind(), kind);
            assert_eq!(net.material(), MaterialTag::Stvk);
            assert_eq!(net.layer_sizes(), &[8, 16, 16, 3]);
        })
        .unwrap();
        let need = required_storage(&bytes).unwrap();
        let weights = 8 * 16 + 16 * 16 + 16 * 3;
        let biases = 16 + 16 + 3; // = the scale count of a quantized net
        let per_kind = match kind {
            WeightKind::F32 => (weights + biases, 0, 0),
            WeightKind::I16 => (2 * biases, weights, 0),
            WeightKind::I8 => (2 * biases, 0, weights),
        };
        assert_eq!((need.reals, need.i16s, need.i8s), per_kind);
    }
}

/// The runtime's f32 forward pass against the host's f64 network, on inputs inside and far
/// outside the training range: agreement to 1e-5 relative to the output's size (floored at
/// 1% of the bound B, so that near-zero outputs are not judged by round-off alone).
#[test]
fn runtime_f32_forward_matches_host_to_1e_5() {
    let mlp = trained();
    let bytes = bytes_of(WeightKind::F32);
    let b = mlp.norm.output_bound * mlp.norm.feature_max[0];
    let worst = with_runtime(&bytes, |net| {
        let mut worst: f64 = 0.0;
        for f in inputs(5000, 1, 1.5) {
            let host = mlp.predict(&f).unwrap();
            let mut out = [0.0f32; 3];
            net.forward(&f, &mut out).unwrap();
            worst = worst.max(max_abs(&host, &out) / inf_norm(&host).max(0.01 * b));
        }
        worst
    })
    .unwrap();
    println!("f32 runtime vs host: max relative difference {worst:.2e}");
    assert!(worst <= 1e-5, "{worst:.2e}");
}

/// Quantized networks against the f32 reference, errors relative to the output scale B
/// (1.5 × the largest training |δu|); also the runtime's quantized arithmetic against the
/// host's f64 evaluation of the very same quantized weights (must agree like f32 does).
#[test]
fn quantized_forward_error_is_bounded() {
    let mlp = trained();
    let b = mlp.norm.output_bound * mlp.norm.feature_max[0];
    let set = inputs(5000, 2, 1.0);
    for (kind, bound) in [(WeightKind::I16, 5e-5), (WeightKind::I8, 1e-2)] {
        let file = NetFile::from_mlp(mlp, kind, MaterialTag::NeoHookean).unwrap();
        let bytes = file.to_bytes().unwrap();
        let (vs_f32, vs_same) = with_runtime(&bytes, |net| {
            let (mut a, mut s): (f64, f64) = (0.0, 0.0);
            for f in &set {
                let mut out = [0.0f32; 3];
                net.forward(f, &mut out).unwrap();
                a = a.max(max_abs(&mlp.predict(f).unwrap(), &out));
                let same = file.forward(f).unwrap();
                s = s.max(max_abs(&same, &out) / inf_norm(&same).max(0.01 * b));
            }
            (a / b, s)
        })
        .unwrap();
        println!("{kind}: max |δu − δu_f32| / B = {vs_f32:.2e}; vs host quantized {vs_same:.2e}");
        assert!(vs_f32 <= bound, "{kind}: {vs_f32:.2e} > {bound:.0e}");
        assert!(vs_same <= 1e-5, "{kind}: {vs_same:.2e}");
        assert!(vs_f32 > 0.0, "quantization must change something");
    }
}

#[test]
fn guard_bounds_output_far_beyond_the_training_range() {
    let mlp = trained();
    for kind in [WeightKind::F32, WeightKind::I16, WeightKind::I8] {
        let bytes = bytes_of(kind);
        with_runtime(&bytes, |net| {
            let bound = net.correction_bound();
            let (lo, hi) = net.feature_range();
            assert!(
                lo.iter()
                    .zip(hi)
                    .all(|(l, h)| *l >= -1.0 && *h <= 1.0 && l < h)
            );
            let mut corner = [0.0f32; 3];
            net.forward(&[1.0; 8], &mut corner).unwrap();
            for f in
                inputs(500, 3, 1e6)
                    .into_iter()
                    .chain([[f32::MAX; 8], [-f32::MAX; 8], [1e6; 8]])
            {
                let mut out = [0.0f32; 3];
                net.forward(&f, &mut out).unwrap();
                let n = out.iter().map(|v| v * v).sum::<f32>().sqrt();
                assert!(out.iter().all(|v| v.is_finite()));
                assert!(n <= bound * (1.0 + 1e-6), "|δu| {n} > B {bound}");
            }
            // 1e6 × beyond the range is clamped onto the range's corner (max of every feature).
            let mut far = [0.0f32; 3];
            net.forward(&[1e6; 8], &mut far).unwrap();
            let mut at = [0.0f32; 3];
            net.forward(&hi.map(|v| v), &mut at).unwrap();
            assert_eq!(far, at);
            // A NaN or infinite feature: an error and a zero correction, never NaN.
            for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
                let mut out = [7.0f32; 3];
                let mut f = [0.5f32; 8];
                f[4] = bad;
                assert_eq!(net.forward(&f, &mut out), Err(ForwardError::NonFiniteInput));
                assert_eq!(out, [0.0; 3]);
            }
            let _ = corner;
        })
        .unwrap();
        let _ = mlp;
    }
}

/// Recomputes the preamble's CRC after a deliberate edit of the payload.
fn recrc(bytes: &mut [u8]) {
    let crc = crc32(&bytes[NET_PREAMBLE_LEN..]);
    bytes[12..16].copy_from_slice(&crc.to_le_bytes());
}

/// Re-encodes the header after `edit` (its length may change) and fixes length and CRC.
fn with_header(bytes: &[u8], edit: impl FnOnce(&mut NetHeader)) -> Vec<u8> {
    let (mut h, rest) = NetHeader::decode(&bytes[NET_PREAMBLE_LEN..]).unwrap();
    edit(&mut h);
    let mut buf = [0u8; NetHeader::MAX_ENCODED_LEN];
    let mut payload = h.encode(&mut buf).unwrap().to_vec();
    payload.extend_from_slice(rest);
    let mut out = net_preamble(&payload).unwrap().to_vec();
    out.extend_from_slice(&payload);
    out
}

fn header_len(bytes: &[u8]) -> usize {
    let payload = &bytes[NET_PREAMBLE_LEN..];
    payload.len() - NetHeader::decode(payload).unwrap().1.len()
}

#[test]
fn every_bit_flip_truncation_and_trailing_byte_is_rejected() {
    for kind in [WeightKind::F32, WeightKind::I8] {
        let bytes = bytes_of(kind);
        for i in 0..bytes.len() {
            for bit in 0..8 {
                let mut b = bytes.clone();
                b[i] ^= 1 << bit;
                let e = load_err(&b);
                assert!(
                    i < NET_PREAMBLE_LEN || e == NetError::ChecksumMismatch,
                    "byte {i} bit {bit}: {e:?}"
                );
            }
        }
        for len in 0..bytes.len() {
            let e = load_err(&bytes[..len]);
            assert!(matches!(e, NetError::Truncated), "len {len}: {e:?}");
        }
        let mut long = bytes.clone();
        long.push(0);
        assert_eq!(load_err(&long), NetError::TrailingBytes);
        // Trailing bytes inside the CRC'd payload (length field updated) are caught too.
        let mut payload = bytes[NET_PREAMBLE_LEN..].to_vec();
        payload.push(0);
        let mut inner = net_preamble(&payload).unwrap().to_vec();
        inner.extend_from_slice(&payload);
        assert_eq!(load_err(&inner), NetError::TrailingBytes);
    }
}

#[test]
fn bad_headers_and_values_are_rejected_even_with_a_valid_crc() {
    let bytes = bytes_of(WeightKind::F32);
    let shape = |e: fn(&mut NetHeader)| load_err(&with_header(&bytes, e));
    assert_eq!(shape(|h| h.sizes[0] = 7), NetError::BadShape);
    assert_eq!(shape(|h| h.sizes[3] = 4), NetError::BadShape);
    assert_eq!(shape(|h| h.sizes[1] = 65), NetError::BadShape);
    assert_eq!(shape(|h| h.sizes[1] = 0), NetError::BadShape);
    assert_eq!(shape(|h| h.sizes[5] = 3), NetError::BadShape);
    assert_eq!(shape(|h| h.layers = 0), NetError::BadShape);
    assert_eq!(shape(|h| h.layers = 9), NetError::BadShape);
    // A consistent-looking but different chain: the byte count no longer matches.
    assert_eq!(shape(|h| h.sizes[1] = 15), NetError::TrailingBytes);
    assert_eq!(shape(|h| h.sizes[1] = 17), NetError::Truncated);
    assert_eq!(shape(|h| h.kind = 3), NetError::UnknownKind(3));
    assert_eq!(shape(|h| h.material = 9), NetError::UnknownMaterial(9));
    assert_eq!(shape(|h| h.metadata_bytes = 5), NetError::Truncated);
    assert_eq!(shape(|h| h.base = 2), NetError::BadHeader);

    let mut b = bytes.clone();
    b[0] = b'X';
    assert_eq!(load_err(&b), NetError::BadMagic);
    let mut b = bytes.clone();
    // Version 0 (absolute outputs) is refused, not misread as relative.
    b[4] = 0;
    assert_eq!(load_err(&b), NetError::UnsupportedVersion(0));
    // Version 1 (seven inputs, no hold) is refused too.
    b[4] = 1;
    assert_eq!(load_err(&b), NetError::UnsupportedVersion(1));
    b[4] = 4;
    assert_eq!(load_err(&b), NetError::UnsupportedVersion(4));
    let mut b = bytes.clone();
    b[6] = 1;
    assert_eq!(load_err(&b), NetError::BadHeader);

    // Values, re-CRC'd so that only the value checks can catch them.
    let arrays = NET_PREAMBLE_LEN + header_len(&bytes);
    let first_weight = arrays + 4 * NORM_FLOATS;
    let set = |at: usize, v: f32| {
        let mut b = bytes.clone();
        b[at..at + 4].copy_from_slice(&v.to_le_bytes());
        recrc(&mut b);
        load_err(&b)
    };
    assert_eq!(
        set(first_weight, f32::NAN),
        NetError::NonFinite(NetSection::Weights)
    );
    assert_eq!(
        set(first_weight + 8, f32::INFINITY),
        NetError::NonFinite(NetSection::Weights)
    );
    assert_eq!(
        set(first_weight, 1e7),
        NetError::OutOfRange(NetSection::Weights)
    );
    let norm = NetSection::Normalisation;
    assert_eq!(set(arrays, f32::NAN), NetError::NonFinite(norm)); // μ_in
    // μ_in, σ_in, f_min, f_max (INPUTS each), μ_out, σ_out (3 each), B.
    let (sigma_in, f_min) = (arrays + 4 * INPUTS, arrays + 8 * INPUTS);
    let (sigma_out, bound) = (arrays + 4 * (4 * INPUTS + 3), arrays + 4 * (4 * INPUTS + 6));
    assert_eq!(set(sigma_in, 0.0), NetError::OutOfRange(norm)); // σ_in = 0
    assert_eq!(set(sigma_in, -1.0), NetError::OutOfRange(norm));
    assert_eq!(set(sigma_in, 1e-12), NetError::OutOfRange(norm)); // range → 1e12
    assert_eq!(set(f_min, 5.0), NetError::OutOfRange(norm)); // f_min > f_max
    assert_eq!(set(sigma_out, 0.0), NetError::OutOfRange(norm));
    assert_eq!(set(bound, 0.0), NetError::OutOfRange(norm));
    assert_eq!(set(bound, -1.0), NetError::OutOfRange(norm));
    // The last four bytes are the output layer's last bias.
    assert_eq!(
        set(bytes.len() - 4, f32::NAN),
        NetError::NonFinite(NetSection::Biases)
    );

    // Quantized: a zero scale and the asymmetric minimum are rejected.
    let q = bytes_of(WeightKind::I8);
    let arrays = NET_PREAMBLE_LEN + header_len(&q);
    let first_scale = arrays + 4 * NORM_FLOATS + 8 * 16;
    let mut b = q.clone();
    b[first_scale..first_scale + 4].copy_from_slice(&0.0f32.to_le_bytes());
    recrc(&mut b);
    assert_eq!(load_err(&b), NetError::OutOfRange(NetSection::Scales));
    let mut b = q.clone();
    b[arrays + 4 * NORM_FLOATS] = 0x80; // i8::MIN
    recrc(&mut b);
    assert_eq!(load_err(&b), NetError::OutOfRange(NetSection::Weights));
}

#[test]
fn storage_too_small_is_an_error() {
    for kind in [WeightKind::F32, WeightKind::I16, WeightKind::I8] {
        let bytes = bytes_of(kind);
        let need = required_storage(&bytes).unwrap();
        let mut reals = vec![0.0f32; need.reals];
        let mut i16s = vec![0i16; need.i16s];
        let mut i8s = vec![0i8; need.i8s];
        assert!(Net::load(&bytes, &mut reals, &mut i16s, &mut i8s).is_ok());
        let e = match kind {
            WeightKind::F32 => Net::load(&bytes, &mut reals[1..], &mut [], &mut []),
            WeightKind::I16 => Net::load(&bytes, &mut reals, &mut i16s[1..], &mut []),
            WeightKind::I8 => Net::load(&bytes, &mut reals, &mut [], &mut i8s[1..]),
        };
        assert_eq!(e.unwrap_err(), NetError::StorageTooSmall);
        assert_eq!(
            Net::load(&bytes, &mut reals[..need.reals - 1], &mut i16s, &mut i8s).unwrap_err(),
            NetError::StorageTooSmall
        );
    }
}

#[test]
fn writer_refuses_what_the_runtime_would_reject() {
    let mut mlp = trained().clone();
    mlp.layers[1].w[3] = f64::NAN;
    assert!(matches!(
        NetFile::from_mlp(&mlp, WeightKind::F32, MaterialTag::Corotational),
        Err(NetFileError::Value("weights"))
    ));
    let mut mlp = trained().clone();
    mlp.layers[0].b[0] = 1e300; // finite in f64, infinite in f32
    assert!(matches!(
        NetFile::from_mlp(&mlp, WeightKind::I8, MaterialTag::Corotational),
        Err(NetFileError::Value("biases"))
    ));
    let mut mlp = trained().clone();
    mlp.norm.output_std[1] = 1e-60; // positive in f64, zero in f32
    let file = NetFile::from_mlp(&mlp, WeightKind::F32, MaterialTag::Corotational).unwrap();
    assert!(matches!(
        file.to_bytes(),
        Err(NetFileError::Runtime(NetError::OutOfRange(
            NetSection::Normalisation
        )))
    ));
    let mut file = NetFile::from_mlp(trained(), WeightKind::F32, MaterialTag::Stvk).unwrap();
    file.layers.pop();
    assert!(matches!(file.to_bytes(), Err(NetFileError::Shape(_))));
    assert_eq!(material_tag(MaterialKind::Linear), None);
    assert_eq!(material_tag(MaterialKind::Stvk), Some(MaterialTag::Stvk));
}

#[test]
fn file_read_and_write_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("n.dwn");
    let file = NetFile::from_mlp(trained(), WeightKind::I16, MaterialTag::Corotational).unwrap();
    file.write(&path).unwrap();
    assert_eq!(NetFile::read(&path).unwrap(), file);
    assert!(matches!(
        NetFile::read(&dir.path().join("missing.dwn")),
        Err(NetFileError::Io { .. })
    ));
}

#[test]
fn the_base_round_trips_and_version_2_files_read_as_linear() {
    let mut file = NetFile::from_mlp(trained(), WeightKind::F32, MaterialTag::NeoHookean).unwrap();
    assert_eq!(file.base, CorrectionBase::Linear);
    file.base = CorrectionBase::ModalWarping;
    let bytes = file.to_bytes().unwrap();
    assert_eq!(
        u16::from_le_bytes([bytes[4], bytes[5]]),
        3,
        "written as version 3"
    );
    let back = NetFile::from_bytes(&bytes).unwrap();
    assert_eq!(back, file);
    assert_eq!(
        with_runtime(&bytes, |n| n.base()).unwrap(),
        CorrectionBase::ModalWarping
    );
    // A version 2 file: the same payload with the version 2 header (no base byte).
    let linear = NetFile::from_mlp(trained(), WeightKind::F32, MaterialTag::NeoHookean).unwrap();
    let v3 = linear.to_bytes().unwrap();
    let h = header_len(&v3);
    let mut payload = v3[NET_PREAMBLE_LEN..NET_PREAMBLE_LEN + h - 1].to_vec();
    assert_eq!(
        v3[NET_PREAMBLE_LEN + h - 1],
        0,
        "the base is the header's last byte"
    );
    payload.extend_from_slice(&v3[NET_PREAMBLE_LEN + h..]);
    let mut v2 = net_preamble(&payload).unwrap().to_vec();
    v2[4..6].copy_from_slice(&2u16.to_le_bytes());
    v2.extend_from_slice(&payload);
    let read = NetFile::from_bytes(&v2).unwrap();
    assert_eq!(read, linear);
    assert_eq!(
        with_runtime(&v2, |n| n.base()).unwrap(),
        CorrectionBase::Linear
    );
    // The tiny golden network is a version 2 file.
    let shipped = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/nets/tiny-neo-hookean.dwn"
    );
    let bytes = std::fs::read(shipped).unwrap();
    assert_eq!(u16::from_le_bytes([bytes[4], bytes[5]]), 2);
    assert_eq!(
        NetFile::from_bytes(&bytes).unwrap().base,
        CorrectionBase::Linear
    );
    // Versions 1 and 4 are refused.
    for v in [1u16, 4] {
        let mut b = v2.clone();
        b[4..6].copy_from_slice(&v.to_le_bytes());
        assert_eq!(load_err(&b), NetError::UnsupportedVersion(v));
    }
}

#[test]
fn fake_quantized_weights_are_the_quantized_files_weights() {
    let (mlp, _) = train(
        &synthetic_set(2000, 11),
        &synthetic_set(200, 12),
        &TrainConfig {
            epochs: 1,
            ..TrainConfig::default()
        },
        &Silent,
    )
    .unwrap();
    let q = mlp.fake_quantized(WeightKind::I8.qmax());
    let file = NetFile::from_mlp(&mlp, WeightKind::I8, MaterialTag::NeoHookean).unwrap();
    for (l, (ql, fl)) in q.layers.iter().zip(&file.layers).enumerate() {
        assert_eq!(ql.b, mlp.layers[l].b, "biases are kept");
        for o in 0..ql.outputs {
            for j in 0..ql.inputs {
                let stored = fl.weights.value(ql.inputs, o, j);
                assert_eq!(
                    ql.w[o * ql.inputs + j],
                    stored,
                    "layer {l} weight ({o}, {j})"
                );
            }
        }
    }
}

/// `fit_i8` keeps the start whose written file deviates less on the validation split, and
/// `weight_file` writes what the run chose: the f32 and i16 files the trained network, the i8
/// file the fit's, or without a fit the tuned network where there is one.
#[test]
fn the_i8_file_comes_from_the_better_start() {
    let train_set = synthetic_set(3000, 21);
    let val = synthetic_set(600, 22);
    let cfg = TrainConfig {
        epochs: 2,
        batch_size: 128,
        seed: 3,
        ..TrainConfig::default()
    };
    let (mlp, _) = train(&train_set, &val, &cfg, &Silent).unwrap();
    let (tuned, _) =
        fine_tune_quantized(&mlp, &train_set, &val, &cfg, WeightKind::I8.qmax(), &Silent).unwrap();
    let tag = MaterialTag::NeoHookean;
    let one = fit_i8(
        &mlp,
        None,
        &train_set,
        &val,
        &RoundingConfig::with_floor(Some(0.02)),
        tag,
        &Silent,
    )
    .unwrap();
    assert_eq!(
        (one.start, one.other_validation, one.floor),
        (I8Start::F32, None, 0.02)
    );
    let two = fit_i8(
        &mlp,
        Some(&tuned),
        &train_set,
        &val,
        &RoundingConfig::default(),
        tag,
        &Silent,
    )
    .unwrap();
    assert_eq!(two.floor, RoundingConfig::default().floor);
    let (kept, other) = (two.fit.best_validation(), two.other_validation.unwrap());
    match two.start {
        I8Start::Tuned => assert!(kept <= other),
        I8Start::F32 => assert!(kept < other),
    }

    let f32_file = weight_file(WeightKind::F32, &mlp, Some(&tuned), Some(&two), tag).unwrap();
    assert!(!f32_file.tuned && !f32_file.fitted);
    assert_eq!(
        f32_file.file,
        NetFile::from_mlp(&mlp, WeightKind::F32, tag).unwrap()
    );
    let i8_file = weight_file(WeightKind::I8, &mlp, Some(&tuned), Some(&two), tag).unwrap();
    assert_eq!(&i8_file.file, two.fit.best());
    assert_eq!(i8_file.tuned, two.start == I8Start::Tuned);
    assert_eq!(i8_file.fitted, two.fit.kept());
    let plain = weight_file(WeightKind::I8, &mlp, Some(&tuned), None, tag).unwrap();
    assert!(plain.tuned && !plain.fitted);
    assert_eq!(
        plain.file,
        NetFile::from_mlp(&tuned, WeightKind::I8, tag).unwrap()
    );
}
