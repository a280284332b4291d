use deepwarp_fem::progress::Silent;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::*;

/// A smooth 8 → 3 function of inputs in [0.1, 1] × [−1, 1]⁷ (feature 0 is |ũ|, a norm), the
/// synthetic target of the fit tests.
pub(crate) fn synthetic(f: &[f32; FEATURES]) -> [f32; TARGETS] {
    // Proportional to |ũ| = x[0], as a warp's correction is.
    let x = f.map(f64::from);
    [
        (x[0] * (x[0].sin() + 0.5 * x[1] * x[2])) as f32,
        (x[0] * ((x[3] - x[4]).tanh() + 0.2 * x[5] * x[5])) as f32,
        (x[0] * (x[6].cos() * x[0] - 0.3 * x[2] + 0.2 * x[7])) as f32,
    ]
}

pub(crate) fn synthetic_set(n: usize, seed: u64) -> Dataset {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let features: Vec<[f32; FEATURES]> = (0..n)
        .map(|_| {
            let mut f: [f32; FEATURES] = std::array::from_fn(|_| rng.random_range(-1.0f32..1.0));
            f[0] = rng.random_range(0.1f32..1.0);
            f
        })
        .collect();
    let targets = features.iter().map(synthetic).collect();
    Dataset { features, targets }
}

fn loss(mlp: &Mlp, x: &[f64], t: &[f64]) -> f64 {
    let n = t.len() / TARGETS;
    let mut g = Grads::zeros_like(mlp);
    let sse = mlp.accumulate_gradient(x, t, 1.0, &mut BatchCache::default(), &mut g);
    sse / (TARGETS * n) as f64
}

#[test]
fn gradient_matches_central_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for hidden in [vec![5, 4], vec![6, 3, 4]] {
        let mut mlp = Mlp::new(&hidden, Normalisation::identity(), &mut rng);
        // Nonzero biases so that their gradients are exercised away from symmetry.
        for l in &mut mlp.layers {
            l.b.iter_mut()
                .for_each(|b| *b = rng.random_range(-0.5..0.5));
        }
        let n = 9;
        let x: Vec<f64> = (0..n * FEATURES)
            .map(|_| rng.random_range(-2.0..2.0))
            .collect();
        let t: Vec<f64> = (0..n * TARGETS)
            .map(|_| rng.random_range(-1.0..1.0))
            .collect();
        let mut g = Grads::zeros_like(&mlp);
        mlp.accumulate_gradient(
            &x,
            &t,
            1.0 / (TARGETS * n) as f64,
            &mut BatchCache::default(),
            &mut g,
        );
        let h = 1e-5;
        let mut worst: f64 = 0.0;
        let mut gmax: f64 = 0.0;
        for l in 0..mlp.layers.len() {
            for which in 0..2 {
                let len = if which == 0 {
                    mlp.layers[l].w.len()
                } else {
                    mlp.layers[l].b.len()
                };
                for i in 0..len {
                    let mut p = mlp.clone();
                    let mut m = mlp.clone();
                    let (pp, mm) = if which == 0 {
                        (&mut p.layers[l].w[i], &mut m.layers[l].w[i])
                    } else {
                        (&mut p.layers[l].b[i], &mut m.layers[l].b[i])
                    };
                    *pp += h;
                    *mm -= h;
                    let fd = (loss(&p, &x, &t) - loss(&m, &x, &t)) / (2.0 * h);
                    let an = if which == 0 {
                        g.layers[l].0[i]
                    } else {
                        g.layers[l].1[i]
                    };
                    worst = worst.max((fd - an).abs());
                    gmax = gmax.max(an.abs());
                }
            }
        }
        let rel = worst / gmax;
        assert!(gmax > 1e-3, "gradient too small to test: {gmax}");
        assert!(
            rel <= 1e-7,
            "hidden {hidden:?}: relative gradient error {rel:.2e}"
        );
    }
}

#[test]
fn training_is_bit_identical_for_a_seed_and_differs_across_seeds() {
    let train_set = synthetic_set(3000, 1);
    let val = synthetic_set(500, 2);
    let cfg = TrainConfig {
        epochs: 2,
        batch_size: 700, // not a multiple of CHUNK: a ragged last chunk in every batch
        seed: 42,
        ..TrainConfig::default()
    };
    let (a, ha) = train(&train_set, &val, &cfg, &Silent).unwrap();
    let (b, hb) = train(&train_set, &val, &cfg, &Silent).unwrap();
    // Bit-identical: compare the raw bits, not a tolerance.
    let bits = |m: &Mlp| -> Vec<u64> {
        m.layers
            .iter()
            .flat_map(|l| l.w.iter().chain(&l.b).map(|v| v.to_bits()))
            .collect()
    };
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(ha.epochs[1].validation, hb.epochs[1].validation);
    // On a single rayon thread too: chunked reduction makes the result thread-count free.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let (c, _) = pool.install(|| train(&train_set, &val, &cfg, &Silent).unwrap());
    assert_eq!(bits(&a), bits(&c));
    let (d, _) = train(&train_set, &val, &TrainConfig { seed: 43, ..cfg }, &Silent).unwrap();
    assert_ne!(bits(&a), bits(&d));
}

#[test]
fn training_fits_a_smooth_function_far_better_than_zero() {
    let train_set = synthetic_set(20_000, 3);
    let val = synthetic_set(2_000, 4);
    let cfg = TrainConfig {
        epochs: 10,
        batch_size: 128,
        seed: 5,
        ..TrainConfig::default()
    };
    let (mlp, hist) = train(&train_set, &val, &cfg, &Silent).unwrap();
    assert_eq!(mlp.sizes(), vec![8, 16, 16, 3]);
    assert_eq!(hist.epochs.len(), 10);
    let zero = val
        .targets
        .iter()
        .flat_map(|t| t.iter().map(|&v| f64::from(v).powi(2)))
        .sum::<f64>()
        / (3 * val.len()) as f64;
    let last = hist.epochs.last().unwrap().validation;
    assert!(
        last.mse < 0.02 * zero,
        "validation mse {:.3e} vs zero predictor {zero:.3e}",
        last.mse
    );
    assert!(last.relative < 0.15, "relative {}", last.relative);
    // Learning happened along the way, not just at the end.
    let first = hist.initial.unwrap().validation.mse;
    assert!(hist.epochs[0].validation.mse < first);
    assert!(last.mse < hist.epochs[0].validation.mse);
}

#[test]
fn stvk_architecture_has_three_hidden_layers() {
    let cfg = TrainConfig::for_material(MaterialKind::Stvk);
    assert_eq!(cfg.hidden, vec![16, 16, 16]);
    let (mlp, _) = train(
        &synthetic_set(300, 1),
        &synthetic_set(50, 2),
        &TrainConfig { epochs: 1, ..cfg },
        &Silent,
    )
    .unwrap();
    assert_eq!(mlp.sizes(), vec![8, 16, 16, 16, 3]);
    assert_eq!(
        TrainConfig::for_material(MaterialKind::NeoHookean).hidden,
        vec![16, 16]
    );
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    let good = synthetic_set(10, 1);
    let cfg = TrainConfig::default();
    assert_eq!(
        train(&Dataset::default(), &good, &cfg, &Silent).unwrap_err(),
        TrainError::Empty("training")
    );
    let mut nan = good.clone();
    nan.features[3][2] = f32::NAN;
    assert_eq!(
        train(&good, &nan, &cfg, &Silent).unwrap_err(),
        TrainError::NonFinite {
            set: "validation",
            index: 3
        }
    );
    let mut short = good.clone();
    short.targets.pop();
    assert!(matches!(
        train(&short, &good, &cfg, &Silent),
        Err(TrainError::LengthMismatch { .. })
    ));
    for bad in [
        TrainConfig {
            hidden: vec![65],
            ..cfg.clone()
        },
        TrainConfig {
            hidden: vec![0, 4],
            ..cfg.clone()
        },
        TrainConfig {
            hidden: vec![4; 8],
            ..cfg.clone()
        },
        TrainConfig {
            epochs: 0,
            ..cfg.clone()
        },
        TrainConfig {
            learning_rate: f64::NAN,
            ..cfg.clone()
        },
    ] {
        assert!(matches!(
            train(&good, &good, &bad, &Silent),
            Err(TrainError::BadConfig(_))
        ));
    }
}

#[test]
fn normalisation_handles_constant_features_and_the_guard_bounds_output() {
    let mut set = synthetic_set(200, 9);
    for f in &mut set.features {
        f[3] = 0.3; // a constant feature, like ν with one Poisson ratio
    }
    let norm = Normalisation::fit(&set.features, &set.targets);
    assert_eq!(norm.input_std[3], 1.0);
    assert!((norm.input_mean[3] - 0.3).abs() < 1e-7);
    // B bounds the relative output δu / |ũ|.
    let max_t = set
        .targets
        .iter()
        .zip(&set.features)
        .map(|(t, f)| {
            let n = t.iter().map(|&v| f64::from(v).powi(2)).sum::<f64>().sqrt();
            n / f64::from(f[0])
        })
        .fold(0.0, f64::max);
    assert!((norm.output_bound - 1.5 * max_t).abs() < 1e-6 * max_t);
    let (mlp, _) = train(
        &set,
        &synthetic_set(20, 2),
        &TrainConfig {
            epochs: 1,
            ..TrainConfig::default()
        },
        &Silent,
    )
    .unwrap();
    for scale in [1.0f32, 1e3, 1e6, -1e6, f32::MAX] {
        let f = [scale; FEATURES];
        let p = mlp.predict(&f).unwrap();
        let n = p.iter().map(|v| v * v).sum::<f64>().sqrt();
        assert!(p.iter().all(|v| v.is_finite()));
        assert!(n <= mlp.norm.output_bound * mlp.norm.feature_max[0] * (1.0 + 1e-12));
    }
    // Far beyond the range the clamp makes every input equivalent to the range's corner.
    assert_eq!(mlp.predict(&[1e6; 8]), mlp.predict(&[1e9; 8]));
    assert_eq!(
        mlp.predict(&[0.0, f32::NAN, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        None
    );
}

/// Corrections that vanish with the displacement as a warp's do (δu ∝ |ũ|², so the relative
/// target y = δu / |ũ| ∝ |ũ|): the relative loss (`relative_floor`) fits the samples whose
/// correction is small far more closely, relative to their size, than the plain loss does,
/// and pays for it on the large ones. Measured: small |ũ| 1.32 → 0.36, large 0.093 → 0.23.
#[test]
fn the_relative_loss_fits_small_corrections_relatively_as_well_as_large_ones() {
    let quadratic = |n: usize, phase: f32| {
        let mut d = synthetic_correction_set(n, phase);
        for (f, t) in d.features.iter().zip(d.targets.iter_mut()) {
            let u = f[0];
            *t = [
                u * u * (1.0 + 0.5 * f[3]),
                u * u * (0.3 - f[4]),
                0.2 * u * u * f[5].cos(),
            ];
        }
        d
    };
    let (train_set, val) = (quadratic(20_000, 0.3), quadratic(4_000, 1.7));
    let cfg = TrainConfig {
        epochs: 6,
        seed: 5,
        ..TrainConfig::default()
    };
    // Relative error of δu on the validation samples with |ũ| below / above `cut`.
    let group = |mlp: &Mlp, small: bool| {
        let (mut num, mut den) = (0.0, 0.0);
        for (f, t) in val.features.iter().zip(&val.targets) {
            if (f[0] < 0.01) != small {
                continue;
            }
            let p = mlp.predict(f).unwrap();
            for c in 0..3 {
                num += (p[c] - f64::from(t[c])).powi(2);
                den += f64::from(t[c]).powi(2);
            }
        }
        (num / den).sqrt()
    };
    let (plain, _) = train(&train_set, &val, &cfg, &Silent).unwrap();
    let relative_cfg = TrainConfig {
        relative_floor: Some(0.005),
        ..cfg
    };
    let (relative, _) = train(&train_set, &val, &relative_cfg, &Silent).unwrap();
    let (ps, pl) = (group(&plain, true), group(&plain, false));
    let (rs, rl) = (group(&relative, true), group(&relative, false));
    eprintln!("small |ũ|: plain {ps:.4}, relative {rs:.4}; large: plain {pl:.4}, relative {rl:.4}");
    assert!(
        rs < 0.5 * ps,
        "small corrections: relative {rs} against plain {ps}"
    );
    assert!(
        rl < 0.3,
        "large corrections: relative {rl} against plain {pl}"
    );
    // Weights: 1 at zero correction, ½ where |y| = c, never above 1.
    let n = &plain.norm;
    let f = train_set.features[0];
    assert_eq!(n.relative_weight(&f, &[0.0; 3], 0.05), 1.0);
    let s = f64::from(f[0]);
    let w = n.relative_weight(&f, &[(0.05 * s) as f32, 0.0, 0.0], 0.05);
    assert!((w - 0.5).abs() < 1e-5, "{w}");
    // A non-positive floor is refused.
    let bad = TrainConfig {
        relative_floor: Some(0.0),
        ..TrainConfig::default()
    };
    assert!(matches!(
        train(&train_set, &val, &bad, &Silent),
        Err(TrainError::BadConfig(_))
    ));
}

#[test]
fn quantization_aware_tuning_beats_quantizing_a_longer_trained_network() {
    // Ternary weights (−s, 0, s): coarse enough that the quantization, not the fit, dominates
    // (quantized, this net's error is a third above its f32 error; tuned, it is back at it).
    let qmax = 1;
    let train_set = synthetic_set(6000, 13);
    let val = synthetic_set(1000, 14);
    let cfg = TrainConfig {
        epochs: 4,
        batch_size: 128,
        seed: 7,
        ..TrainConfig::default()
    };
    let (mlp, _) = train(&train_set, &val, &cfg, &Silent).unwrap();
    let more = TrainConfig {
        epochs: 3,
        ..cfg.clone()
    };
    let (tuned, hist) = fine_tune_quantized(&mlp, &train_set, &val, &more, qmax, &Silent).unwrap();
    let (longer, _) = train(&train_set, &val, &TrainConfig { epochs: 7, ..cfg }, &Silent).unwrap();
    let quantized = |m: &Mlp| evaluate(&m.fake_quantized(qmax), &val).relative;
    let (t, l, start) = (quantized(&tuned), quantized(&longer), quantized(&mlp));
    assert!(
        t < 0.7 * l,
        "tuned {t:.4} vs quantized after as many epochs {l:.4}"
    );
    assert!(
        t < 0.7 * start,
        "tuned {t:.4} vs quantized before tuning {start:.4}"
    );
    // The history reports the quantized network.
    let last = hist.epochs.last().unwrap().validation.relative;
    assert!((last - t).abs() <= 1e-12 * t.max(1.0), "{last} vs {t}");
    assert_eq!(tuned.sizes(), mlp.sizes());
}

#[test]
fn quantization_aware_tuning_refuses_no_levels() {
    let data = synthetic_set(300, 1);
    let (mlp, _) = train(
        &data,
        &data,
        &TrainConfig {
            epochs: 1,
            ..TrainConfig::default()
        },
        &Silent,
    )
    .unwrap();
    let err = fine_tune_quantized(&mlp, &data, &data, &TrainConfig::default(), 0, &Silent);
    assert!(matches!(err, Err(TrainError::BadConfig(_))));
}
