use super::*;
use crate::net::MaterialTag;
use crate::train::tests::synthetic_set;
use crate::train::{TrainConfig, train};
use deepwarp_fem::progress::Silent;

fn f32_file(seed: u64) -> NetFile {
    let cfg = TrainConfig {
        epochs: 3,
        batch_size: 128,
        seed,
        ..TrainConfig::default()
    };
    let mlp = train(
        &synthetic_set(6000, 31),
        &synthetic_set(500, 32),
        &cfg,
        &Silent,
    )
    .unwrap()
    .0;
    NetFile::from_mlp(&mlp, WeightKind::F32, MaterialTag::NeoHookean).unwrap()
}

#[test]
fn fitted_levels_follow_the_reference_closer_than_the_nearest_ones() {
    let net = f32_file(5);
    let (train_set, val) = (synthetic_set(6000, 31), synthetic_set(2000, 33));
    let cfg = RoundingConfig {
        samples: 3000,
        passes: 3,
        ..RoundingConfig::default()
    };
    let fit = fit_rounding(&net, &net, WeightKind::I8, &train_set, &val, &cfg, &Silent).unwrap();
    println!(
        "changed {} in {} passes: train {:.3e} → {:.3e}, validation {:.3e} → {:.3e}",
        fit.changed,
        fit.passes,
        fit.train_nearest,
        fit.train_fitted,
        fit.validation_nearest,
        fit.validation_fitted
    );
    assert!(fit.changed > 0);
    assert!(fit.train_fitted < 0.9 * fit.train_nearest);
    assert_eq!(fit.refined, cfg.refine);
    assert!(
        fit.train_fitted < fit.train_levels,
        "the refinement lowers the deviation: {} → {}",
        fit.train_levels,
        fit.train_fitted
    );
    assert!(fit.kept(), "held-out samples must gain too");
    assert_eq!(fit.best(), &fit.file);

    // The scored figures are what the files do: recompute them independently, with the
    // host's reference evaluation of each file.
    let nearest = requantize(net.clone(), WeightKind::I8).unwrap();
    assert_eq!(nearest, fit.nearest);
    let score = |q: &NetFile| {
        let (mut num, mut den) = (0.0, 0.0);
        for (f, t) in val.features.iter().zip(&val.targets) {
            let (a, b) = (q.forward(f).unwrap(), net.forward(f).unwrap());
            let s = f64::from(f[0].min(net.norm.feature_max[0])).max(1e-12);
            let y2: f64 = t.iter().map(|&v| (f64::from(v) / s).powi(2)).sum();
            let w = cfg.floor * cfg.floor / (y2 + cfg.floor * cfg.floor);
            num += w * (0..3).map(|c| ((a[c] - b[c]) / s).powi(2)).sum::<f64>();
            den += w;
        }
        (num / den).sqrt()
    };
    let (sn, sf) = (score(&nearest), score(&fit.file));
    assert!(
        (sn / fit.validation_nearest - 1.0).abs() < 1e-3,
        "{sn} {}",
        fit.validation_nearest
    );
    assert!(
        (sf / fit.validation_fitted - 1.0).abs() < 1e-3,
        "{sf} {}",
        fit.validation_fitted
    );

    // Every level within one step of W / s (s the nearest rounding's scale), every scale
    // positive, and a file the runtime loads. Without the refinement the scales and the
    // hidden layers' biases are the nearest rounding's, and the deviation is the levels'.
    let plain = fit_rounding(
        &net,
        &net,
        WeightKind::I8,
        &train_set,
        &val,
        &RoundingConfig {
            refine: 0,
            ..cfg.clone()
        },
        &Silent,
    )
    .unwrap();
    assert_eq!(plain.train_fitted, fit.train_levels);
    assert!(fit.validation_fitted < plain.validation_fitted);
    let last = net.layers.len() - 1;
    for (l, (((src, a), b), p)) in net
        .layers
        .iter()
        .zip(&nearest.layers)
        .zip(&fit.file.layers)
        .zip(&plain.file.layers)
        .enumerate()
    {
        let (
            LayerWeights::I8 { scales: sa, .. },
            LayerWeights::I8 { q, scales },
            LayerWeights::I8 { q: qp, scales: sp },
        ) = (&a.weights, &b.weights, &p.weights)
        else {
            panic!("i8 layers expected");
        };
        assert_eq!(sa, sp);
        assert_eq!(q, qp, "the refinement keeps the levels");
        assert!(scales.iter().all(|&s| s > 0.0 && s.is_finite()));
        for (k, &level) in q.iter().enumerate() {
            let (o, j) = (k / src.inputs, k % src.inputs);
            let r = src.weights.value(src.inputs, o, j) / f64::from(sa[o]);
            assert!(
                (f64::from(level) - r).abs() <= 1.0 + 1e-9,
                "level {level} for {r}"
            );
            assert!(level != -128);
        }
        if l < last {
            assert_eq!(a.biases, p.biases);
        }
    }
    fit.file.to_bytes().unwrap();

    // The same levels whatever the thread count.
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| fit_rounding(&net, &net, WeightKind::I8, &train_set, &val, &cfg, &Silent))
        .unwrap();
    assert_eq!(one.file, fit.file);
}

#[test]
fn refuses_what_it_cannot_fit() {
    let net = f32_file(6);
    let set = synthetic_set(200, 34);
    let cfg = RoundingConfig::default();
    let i8 = requantize(net.clone(), WeightKind::I8).unwrap();
    let fit = |r: &NetFile, s: &NetFile, k, t: &Dataset| {
        fit_rounding(r, s, k, t, &set, &cfg, &Silent).map(|_| ())
    };
    assert!(
        fit(&i8, &net, WeightKind::I8, &set).is_err(),
        "quantized reference"
    );
    assert!(
        fit(&net, &i8, WeightKind::I8, &set).is_err(),
        "quantized source"
    );
    assert!(
        fit(&net, &net, WeightKind::F32, &set).is_err(),
        "f32 is no quantization"
    );
    let empty = Dataset::default();
    assert!(
        fit(&net, &net, WeightKind::I8, &empty).is_err(),
        "no samples"
    );
    let mut nan = synthetic_set(10, 35);
    nan.features.iter_mut().for_each(|f| f[2] = f32::NAN);
    assert!(
        fit(&net, &net, WeightKind::I8, &nan).is_err(),
        "no finite sample"
    );
}
