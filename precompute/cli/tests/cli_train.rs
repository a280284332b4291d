//! `deepwarp train` as a user runs it: on a tiny `train-data` folder it writes the three
//! network files (each one the runtime's loader accepts), the training curve and the JSON
//! contract fields; the same seed gives the same bytes; bad input fails cleanly.

mod common;

use common::*;

use std::path::{Path, PathBuf};

fn tiny_data(dir: &Path) -> String {
    let mesh = dir.join("b.msh").to_string_lossy().into_owned();
    assert_ok(&deepwarp(&[
        "mesh", "beam", "--size", "6,1,1", "--cells", "12,2,2", "-o", &mesh,
    ]));
    let data = dir.join("data").to_string_lossy().into_owned();
    assert_ok(&deepwarp(&[
        "train-data",
        "--mesh",
        &mesh,
        "--material",
        "neo-hookean",
        "--young",
        "1e5",
        "--poisson",
        "0.3",
        "--fix",
        "x<=0.001",
        "--poses",
        "6",
        "--circular",
        "2",
        "--seed",
        "5",
        "-o",
        &data,
    ]));
    data
}

/// `deepwarp train` for two epochs on `data` (Neo-Hookean), writing `out` and its JSON beside
/// it (`out` with the extension `json`); the JSON, parsed.
fn train_tiny(data: &str, out: &Path, extra: &[&str]) -> serde_json::Value {
    let json = out.with_extension("json");
    let mut a = vec![
        "train",
        "--data",
        data,
        "--material",
        "neo-hookean",
        "--epochs",
        "2",
        "-o",
        out.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ];
    a.extend(extra);
    assert_ok(&deepwarp(&a));
    common::json(&json)
}

#[test]
fn train_writes_three_valid_networks_and_the_contract_fields() {
    let t = tempfile::tempdir().unwrap();
    let data = tiny_data(t.path());
    let net = t.path().join("nh.dwn");
    let json = t.path().join("train.json");
    let svg = t.path().join("curve.svg");
    let args = [
        "train",
        "--data",
        &data,
        "--material",
        "neo-hookean",
        "--epochs",
        "3",
        "--seed",
        "7",
        "-o",
        net.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ];
    assert_ok(&deepwarp(&args));
    let v = common::json(Path::new(&json));
    for key in [
        "train_error",
        "validation_error",
        "test_error",
        "epochs",
        "wall_seconds",
    ] {
        assert!(v[key].is_number(), "missing {key}");
    }
    assert_eq!(v["epochs"], 3);
    let svg_text = std::fs::read_to_string(&svg).unwrap();
    assert!(svg_text.starts_with("<svg") || svg_text.starts_with("<?xml"));
    let first = std::fs::read(&net).unwrap();
    for path in [
        net.clone(),
        t.path().join("nh.i16.dwn"),
        t.path().join("nh.i8.dwn"),
    ] {
        let file = deepwarp_learn::net::NetFile::read(&path)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(file.sizes(), vec![8, 16, 16, 3]);
    }
    // Same seed, same data: the same bytes.
    assert_ok(&deepwarp(&args));
    assert_eq!(
        std::fs::read(&net).unwrap(),
        first,
        "training is deterministic for a seed"
    );
}

#[test]
fn train_rejects_bad_input_without_output() {
    let t = tempfile::tempdir().unwrap();
    let data = tiny_data(t.path());
    let net = t.path().join("x.dwn");
    let n = net.to_str().unwrap();
    let missing = t.path().join("nope").to_string_lossy().into_owned();
    // `train --data DATA --material MAT EXTRA… -o NET`.
    let args = |data: &str, mat: &str, extra: &[&str]| -> Vec<String> {
        let mut a = vec!["train", "--data", data, "--material", mat];
        a.extend(extra);
        a.extend(["-o", n]);
        a.into_iter().map(String::from).collect()
    };
    for (args, needle) in [
        (args(&missing, "stvk", &[]), "nope"),
        (args(&data, "linear", &[]), "linear"),
        (args(&data, "gel", &[]), "unknown material"),
        (args(&data, "stvk", &["--epochs", "0"]), "--epochs"),
        (args(&data, "stvk", &["--hidden", "16,x"]), "--hidden"),
        (
            args(&data, "stvk", &["--qat-epochs", "1", "--qat-lr", "0"]),
            "--qat-lr",
        ),
        (
            args(&data, "stvk", &["--qat-epochs", "1", "--quantize", "f32"]),
            "--qat-epochs",
        ),
        (
            args(&data, "stvk", &["--i8-relative-loss", "0"]),
            "--i8-relative-loss",
        ),
        (
            args(
                &data,
                "stvk",
                &["--i8-relative-loss", "0.01", "--i8-rounding", "nearest"],
            ),
            "--i8-relative-loss",
        ),
        (
            args(&data, "stvk", &["--i8-refine", "10", "--quantize", "i16"]),
            "--i8-refine",
        ),
    ] {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = deepwarp(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} should fail");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!net.exists(), "no partial output");
    }
}

/// The whole method in miniature, fast enough for CI: registered training data on a small
/// beam, a short training run, and `compare` on a load direction that was not drawn in
/// training. DeepWarp must beat both the linear solution and stiffness warping alone (seen
/// when written: linear 0.85, warped linear 0.30, DeepWarp 0.15 relative error).
#[test]
fn tiny_pipeline_beats_linear_on_a_held_out_direction() {
    let t = tempfile::tempdir().unwrap();
    let mesh = t.path().join("b.msh").to_string_lossy().into_owned();
    assert_ok(&deepwarp(&[
        "mesh", "beam", "--size", "6,1,1", "--cells", "12,2,2", "-o", &mesh,
    ]));
    let data = t.path().join("data").to_string_lossy().into_owned();
    let body = [
        "--mesh",
        mesh.as_str(),
        "--material",
        "neo-hookean",
        "--young",
        "1e5",
        "--poisson",
        "0.3",
        "--fix",
        "x<=0.001",
    ];
    let mut a = vec!["train-data"];
    a.extend(body);
    a.extend(["--poses", "32", "--seed", "5", "-o", &data]);
    assert_ok(&deepwarp(&a));
    let net = t.path().join("nh.dwn").to_string_lossy().into_owned();
    assert_ok(&deepwarp(&[
        "train",
        "--data",
        &data,
        "--material",
        "neo-hookean",
        "--epochs",
        "10",
        "-o",
        &net,
    ]));
    let json = t.path().join("c.json").to_string_lossy().into_owned();
    let mut a = vec!["compare"];
    a.extend(body);
    a.extend([
        "--load",
        "gravity:0.3,-0.5,0.2",
        "--net",
        &net,
        "--modes",
        "20",
        "--json",
        &json,
    ]);
    assert_ok(&deepwarp(&a));
    let v = common::json(Path::new(&json));
    assert_eq!(v["truth_converged"], true);
    let st = &v["truth_stretches"];
    let (lo, hi, det) = (
        st["min"].as_f64().unwrap(),
        st["max"].as_f64().unwrap(),
        st["min_det_f"].as_f64().unwrap(),
    );
    assert!(0.0 < lo && lo < 1.0 && 1.0 < hi && det > 0.0, "{st}");
    let e = &v["relative_error"];
    let (lin, warped, dw) = (
        e["linear"].as_f64().unwrap(),
        e["warped_linear"].as_f64().unwrap(),
        e["deepwarp"].as_f64().unwrap(),
    );
    assert!(dw < 0.5 * lin, "deepwarp {dw} vs linear {lin}");
    assert!(dw < warped, "deepwarp {dw} vs warped linear {warped}");
    // The no_std runtime itself (20 modes, warping, the embedded network) agrees with the host
    // evaluation, and i8 weights add little.
    let rt = e["deepwarp_runtime"].as_f64().unwrap();
    let rt8 = e["deepwarp_runtime_i8"].as_f64().unwrap();
    assert!(rt < 0.5 * lin, "runtime deepwarp {rt} vs linear {lin}");
    assert!(rt8 < 1.1 * rt + 0.01, "i8 {rt8} vs f32 {rt}");
    // The geometric-warp baselines (paper eqs. 4, 5), full and r-mode, and the evaluation's
    // names for the quantized runtime results are reported, with finite errors and times.
    for key in [
        "modal_warping",
        "rotation_strain",
        "modal_warping_modal",
        "rotation_strain_modal",
        "deepwarp_i16",
        "deepwarp_i8",
    ] {
        for table in ["relative_error", "max_node_error", "ms"] {
            let x = v[table][key].as_f64();
            assert!(
                x.is_some_and(f64::is_finite),
                "{table}.{key}: {:?}",
                v[table][key]
            );
        }
    }
    assert!(
        v["ms"]["rotation_strain_setup"]
            .as_f64()
            .is_some_and(f64::is_finite)
    );
    assert_eq!(e["deepwarp_i8"], e["deepwarp_runtime_i8"]);
    assert_eq!(e["deepwarp_i16"], e["deepwarp_runtime_i16"]);
}

/// `--data` twice: the folders' samples are trained on together — twice the training samples
/// of one folder, both folders in the network's provenance — and a missing second folder fails
/// cleanly without output.
#[test]
fn train_joins_several_data_folders() {
    let t = tempfile::tempdir().unwrap();
    let data = tiny_data(t.path());
    let copy = t.path().join("copy");
    std::fs::create_dir(&copy).unwrap();
    for entry in std::fs::read_dir(&data).unwrap() {
        let p = entry.unwrap().path();
        std::fs::copy(&p, copy.join(p.file_name().unwrap())).unwrap();
    }
    let run = |folders: &[&str], name: &str| {
        let net = t.path().join(format!("{name}.dwn"));
        let json = t.path().join(format!("{name}.json"));
        let mut args = vec!["train".to_string()];
        for f in folders {
            args.extend(["--data".to_string(), f.to_string()]);
        }
        for a in [
            "--material",
            "neo-hookean",
            "--epochs",
            "1",
            "--quantize",
            "f32",
            "-o",
        ] {
            args.push(a.into());
        }
        args.push(net.to_string_lossy().into_owned());
        args.extend(["--json".into(), json.to_string_lossy().into_owned()]);
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        (deepwarp(&refs), net, json)
    };
    let (out, _, one) = run(&[&data], "one");
    assert_ok(&out);
    let copy_s = copy.to_string_lossy().into_owned();
    let (out, net, two) = run(&[&data, &copy_s], "two");
    assert_ok(&out);
    let samples = |p: &Path| common::json(p)["train_samples"].as_u64().unwrap();
    assert_eq!(samples(&two), 2 * samples(&one));
    let file = deepwarp_learn::net::NetFile::read(&net).unwrap();
    let meta = String::from_utf8(file.metadata.clone()).unwrap();
    assert!(
        meta.contains("\"more_data\"") && meta.contains("copy"),
        "{meta}"
    );
    let missing = t.path().join("missing").to_string_lossy().into_owned();
    let (out, net, _) = run(&[&data, &missing], "bad");
    assert_fails(&out, "missing", &[&net]);
}

/// `--i8-rounding`: by default the i8 levels are fitted to the data and kept only where they
/// deviate less from the f32 network on the validation split, which the JSON reports and the
/// provenance records; `nearest` writes the f32 network's plain quantization; an unknown mode
/// is refused.
#[test]
fn fitted_i8_rounding_is_reported_and_nearest_is_the_plain_quantization() {
    use deepwarp_learn::net::{LayerWeights, NetFile};
    let t = tempfile::tempdir().unwrap();
    let data = tiny_data(t.path());
    let train = |stem: &str, extra: &[&str]| {
        train_tiny(&data, &t.path().join(format!("{stem}.dwn")), extra)
    };
    let read = |stem: &str| NetFile::read(&t.path().join(format!("{stem}.dwn"))).unwrap();

    let v = train("fitted", &[]);
    let r = &v["i8_rounding"];
    let f = |k: &str| r[k].as_f64().unwrap();
    assert!(f("train_fitted") < f("train_nearest"), "{r}");
    let kept = f("validation_fitted") < f("validation_nearest");
    assert_eq!(r["kept"], kept);
    assert!(r["passes"].as_u64().unwrap() >= 1);
    // Weights further than half a step from the f32 network's: none for the plain
    // quantization, some for fitted levels.
    let off_nearest = |f32_stem: &str, i8_stem: &str| {
        let (w, q) = (read(f32_stem), read(i8_stem));
        let mut n = 0;
        for (a, b) in w.layers.iter().zip(&q.layers) {
            let LayerWeights::I8 { scales, .. } = &b.weights else {
                panic!("{i8_stem}: i8 weights expected");
            };
            for k in 0..a.inputs * a.outputs {
                let (o, j) = (k / a.inputs, k % a.inputs);
                let d = (a.weights.value(a.inputs, o, j) - b.weights.value(b.inputs, o, j)).abs();
                n += usize::from(d > 0.5 * f64::from(scales[o]) * (1.0 + 1e-4));
            }
        }
        n
    };
    let meta = String::from_utf8(read("fitted.i8").metadata).unwrap();
    if kept {
        assert!(r["changed_weights"].as_u64().unwrap() > 0);
        assert!(off_nearest("fitted", "fitted.i8") > 0);
        assert!(meta.contains("\"i8_rounding\":\"fitted\""), "{meta}");
    } else {
        assert_eq!(off_nearest("fitted", "fitted.i8"), 0);
        assert!(!meta.contains("i8_rounding"), "{meta}");
    }
    for stem in ["fitted", "fitted.i16"] {
        let m = String::from_utf8(read(stem).metadata).unwrap();
        assert!(!m.contains("i8_rounding"), "{stem}: {m}");
    }

    let v = train("nearest", &["--i8-rounding", "nearest"]);
    assert!(v.get("i8_rounding").is_none(), "{v}");
    assert_eq!(off_nearest("nearest", "nearest.i8"), 0);
    assert_eq!(read("nearest").layers, read("fitted").layers);
    assert_eq!(read("nearest.i16").layers, read("fitted.i16").layers);

    let v = train("only-f32", &["--quantize", "f32"]);
    assert!(v.get("i8_rounding").is_none(), "{v}");

    let out = t.path().join("bad.dwn");
    let o = deepwarp(&[
        "train",
        "--data",
        &data,
        "--material",
        "neo-hookean",
        "--i8-rounding",
        "stochastic",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_fails(&o, "stochastic", &[&out]);
}

/// `deepwarp quantize`: an existing f32 network fitted on the same data gets the levels `train`
/// gives it; `--rounding nearest` is the plain quantization, also to i16; bad input gets one
/// line and no output.
#[test]
fn quantize_fits_an_existing_network_as_train_does() {
    use deepwarp_learn::net::{NetFile, WeightKind, requantize};
    let t = tempfile::tempdir().unwrap();
    let data = tiny_data(t.path());
    let net = t.path().join("nh.dwn");
    let trained = train_tiny(&data, &net, &[]);
    let path = |name: &str| t.path().join(name).to_string_lossy().into_owned();
    let quantize = |extra: &[&str]| {
        let mut a = vec!["quantize", "--net", net.to_str().unwrap()];
        a.extend(extra);
        deepwarp(&a)
    };
    let read = |name: &str| NetFile::read(&t.path().join(name)).unwrap();

    let (q, qj) = (path("q.i8.dwn"), path("q.json"));
    assert_ok(&quantize(&["--data", &data, "-o", &q, "--json", &qj]));
    let v = common::json(Path::new(&qj));
    assert_eq!(v["weights"], "i8");
    assert_eq!(v["rounding"], "fitted");
    for k in [
        "kept",
        "changed_weights",
        "validation_fitted",
        "validation_nearest",
    ] {
        assert_eq!(v["fit"][k], trained["i8_rounding"][k], "{k}");
    }
    assert_eq!(read("q.i8.dwn").layers, read("nh.i8.dwn").layers);
    let meta = String::from_utf8(read("q.i8.dwn").metadata).unwrap();
    assert!(meta.contains("\"weights\":\"i8\""), "{meta}");
    assert_eq!(
        meta.contains("\"i8_rounding\":\"fitted\""),
        v["fit"]["kept"] == true,
        "{meta}"
    );

    // No pass: no level moves (the biases and scales may).
    let (p0, p0j) = (path("p0.i8.dwn"), path("p0.json"));
    assert_ok(&quantize(&[
        "--data", &data, "--passes", "0", "-o", &p0, "--json", &p0j,
    ]));
    let v = common::json(Path::new(&p0j));
    assert_eq!(v["fit"]["passes"], 0);
    assert_eq!(v["fit"]["changed_weights"], 0);

    for (weights, kind) in [("i8", WeightKind::I8), ("i16", WeightKind::I16)] {
        let out = path(&format!("n.{weights}.dwn"));
        assert_ok(&quantize(&[
            "--rounding",
            "nearest",
            "--weights",
            weights,
            "-o",
            &out,
        ]));
        let plain = requantize(read("nh.dwn"), kind).unwrap();
        assert_eq!(read(&format!("n.{weights}.dwn")).layers, plain.layers);
    }

    let out = path("bad.dwn");
    let i8_net = path("nh.i8.dwn");
    let missing = path("none.dwn");
    let other = path("wide.dwn");
    assert_ok(&deepwarp(&[
        "train",
        "--data",
        &data,
        "--material",
        "neo-hookean",
        "--epochs",
        "1",
        "--hidden",
        "8",
        "--quantize",
        "f32",
        "-o",
        &other,
    ]));
    for (args, needle) in [
        (vec!["-o", out.as_str()], "--data"),
        (
            vec!["--data", &data, "--from", &other, "-o", &out],
            "differ",
        ),
        (
            vec!["--data", &data, "--relative-loss", "0", "-o", &out],
            "--relative-loss",
        ),
        (vec!["--data", &missing, "-o", &out], "none.dwn"),
    ] {
        assert_fails(&quantize(&args), needle, &[Path::new(&out)]);
    }
    for (net_arg, needle) in [(&i8_net, "f32"), (&missing, "none.dwn")] {
        let o = deepwarp(&[
            "quantize",
            "--net",
            net_arg,
            "--rounding",
            "nearest",
            "-o",
            &out,
        ]);
        assert_fails(&o, needle, &[Path::new(&out)]);
    }
}

/// `train --i8-relative-loss C` fits the i8 levels at the floor C, as `quantize
/// --relative-loss C` does from the same f32 network and data; without it the floor is the
/// training's (0.05 with an unweighted loss). `--i8-refine N` / `quantize --refine N` set the
/// refinement of scales and biases alike; with 0 the file is the levels' alone.
#[test]
fn the_i8_fit_floor_and_refinement_are_the_ones_given() {
    use deepwarp_learn::net::NetFile;
    let t = tempfile::tempdir().unwrap();
    let data = tiny_data(t.path());
    let (a, b) = (t.path().join("a.dwn"), t.path().join("b.dwn"));
    let va = train_tiny(&data, &a, &[]);
    let vb = train_tiny(&data, &b, &["--i8-relative-loss", "0.01"]);
    assert_eq!(va["i8_rounding"]["relative_loss"], 0.05);
    assert_eq!(vb["i8_rounding"]["relative_loss"], 0.01);
    // `quantize --net NET --data DATA FLAG VALUE -o OUT`, which must succeed.
    let quantize = |net: &Path, flag: &str, value: &str, out: &Path| {
        assert_ok(&deepwarp(&[
            "quantize",
            "--net",
            net.to_str().unwrap(),
            "--data",
            &data,
            flag,
            value,
            "-o",
            out.to_str().unwrap(),
        ]));
    };
    let q = t.path().join("q.i8.dwn");
    quantize(&b, "--relative-loss", "0.01", &q);
    let read = |p: &Path| NetFile::read(p).unwrap().layers;
    assert_eq!(read(&q), read(&t.path().join("b.i8.dwn")));
    let va_fit = &va["i8_rounding"]["validation_fitted"];
    assert_ne!(
        va_fit, &vb["i8_rounding"]["validation_fitted"],
        "another objective"
    );

    let c = t.path().join("c.dwn");
    let vc = train_tiny(&data, &c, &["--i8-refine", "0"]);
    let (fa, fc) = (&va["i8_rounding"], &vc["i8_rounding"]);
    assert_eq!(fa["refine_steps"], 300);
    assert_eq!(fc["refine_steps"], 0);
    assert_eq!(fc["train_levels"], fc["train_fitted"]);
    assert_eq!(
        fa["train_levels"], fc["train_fitted"],
        "same levels before it"
    );
    let f = |v: &serde_json::Value| v.as_f64().unwrap();
    assert!(f(&fa["train_fitted"]) < f(&fa["train_levels"]));
    let q0 = t.path().join("q0.i8.dwn");
    quantize(&c, "--refine", "0", &q0);
    assert_eq!(read(&q0), read(&t.path().join("c.i8.dwn")));
    assert_ne!(
        read(&q0),
        read(&t.path().join("a.i8.dwn")),
        "refined scales"
    );
}

/// `--qat-epochs`: the i8 network is tuned and written if it beats the f32 network quantized on
/// the validation split (else the quantized one is), the f32 and i16 files are the same as
/// without it, the provenance and the JSON say which; `compare --net-i8` runs the runtime's i8
/// rows on a given i8 file and refuses a file that is not i8.
#[test]
fn quantization_aware_i8_file_and_compare_net_i8() {
    let t = tempfile::tempdir().unwrap();
    let data = tiny_data(t.path());
    let train = |out: &Path, extra: &[&str]| train_tiny(&data, out, extra);
    let plain = t.path().join("plain.dwn");
    let tuned = t.path().join("tuned.dwn");
    let vp = train(&plain, &[]);
    let vt = train(&tuned, &["--qat-epochs", "2", "--qat-lr", "1e-3"]);
    assert_eq!(vp["qat_epochs"], 0);
    assert_eq!(vp["qat_history"].as_array().map(Vec::len), Some(0));
    assert_eq!(vp["qat_kept"], false);
    assert!(vp.get("qat_validation").is_none());
    assert_eq!(vt["qat_epochs"], 2);
    assert_eq!(vt["qat_history"].as_array().map(Vec::len), Some(2));
    let val = |k: &str| vt["qat_validation"][k].as_f64().unwrap();
    let kept = val("tuned") < val("quantized");
    assert_eq!(vt["qat_kept"], kept);
    let read = |p: PathBuf| deepwarp_learn::net::NetFile::read(&p).unwrap();
    let (f_plain, f_tuned) = (read(plain.clone()), read(tuned.clone()));
    assert_eq!(
        f_plain.layers, f_tuned.layers,
        "the f32 network is unaffected"
    );
    let i16 = |stem: &str| read(t.path().join(format!("{stem}.i16.dwn")));
    assert_eq!(i16("plain").layers, i16("tuned").layers);
    let i8_plain = read(t.path().join("plain.i8.dwn"));
    let i8_tuned = read(t.path().join("tuned.i8.dwn"));
    let meta = String::from_utf8(i8_tuned.metadata.clone()).unwrap();
    // With the tuning kept, the levels are fitted from both starts and the one whose file
    // deviates less on the validation split is written.
    let fit = &vt["i8_rounding"];
    let written = |f: &serde_json::Value| {
        let k = if f["kept"] == true {
            "validation_fitted"
        } else {
            "validation_nearest"
        };
        f[k].as_f64().unwrap()
    };
    assert_eq!(vp["i8_rounding"]["start"], "f32");
    assert!(vp["i8_rounding"].get("other_start_validation").is_none());
    if kept {
        let other = fit["other_start_validation"].as_f64().unwrap();
        assert!(written(fit) <= other || fit["start"] == "f32", "{fit}");
        assert!(fit["start"] == "tuned" || written(fit) < other, "{fit}");
    } else {
        assert_eq!(fit["start"], "f32");
    }
    if kept && fit["start"] == "tuned" {
        assert_ne!(i8_plain.layers, i8_tuned.layers, "the i8 network was tuned");
        assert!(meta.contains("\"qat_epochs\":2"), "{meta}");
    } else {
        assert_eq!(
            i8_plain.layers, i8_tuned.layers,
            "the levels were fitted from the f32 network"
        );
        assert!(!meta.contains("qat"), "{meta}");
    }
    assert!(
        !String::from_utf8(f_tuned.metadata.clone())
            .unwrap()
            .contains("qat")
    );

    let compare = |extra: &[&str]| compare_tiny(t.path(), &plain, extra);
    // Another seed's i8 network: the runtime's i8 rows must change with it.
    let other = t.path().join("other.dwn");
    train(&other, &["--seed", "9"]);
    let i8_path = t.path().join("other.i8.dwn").to_string_lossy().into_owned();
    let errors = |extra: &[&str]| {
        let (out, json) = compare(extra);
        assert_ok(&out);
        let v = common::json(&json);
        v["relative_error"].clone()
    };
    let quantized = errors(&["--modes", "6"]);
    let given = errors(&["--modes", "6", "--net-i8", &i8_path]);
    assert_eq!(quantized["deepwarp_runtime"], given["deepwarp_runtime"]);
    assert_ne!(
        quantized["deepwarp_runtime_i8"],
        given["deepwarp_runtime_i8"]
    );
    assert_eq!(given["deepwarp_i8"], given["deepwarp_runtime_i8"]);
    for (extra, needle) in [
        (
            vec!["--modes", "6", "--net-i8", plain.to_str().unwrap()],
            "not i8",
        ),
        (vec!["--net-i8", i8_path.as_str()], "--modes"),
    ] {
        let (out, json) = compare(&extra);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{extra:?} should fail");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(err.contains(needle), "{extra:?}: {err}");
        assert!(!json.exists(), "no partial output");
    }
}

/// `--base modal-warping`: the file says so (header and provenance), the network differs from
/// the linear-base one on the same data, and `compare` evaluates it the same way on the host
/// and in the runtime (the r-mode host DeepWarp against the runtime's, same ũ).
#[test]
fn modal_warping_base_is_written_and_evaluated_alike_on_host_and_runtime() {
    let t = tempfile::tempdir().unwrap();
    let data = tiny_data(t.path());
    let net = |name: &str, extra: &[&str]| {
        let out = t.path().join(name);
        let mut a = vec![
            "train",
            "--data",
            &data,
            "--material",
            "neo-hookean",
            "--epochs",
            "3",
            "--quantize",
            "f32",
            "-o",
            out.to_str().unwrap(),
        ];
        a.extend(extra);
        assert_ok(&deepwarp(&a));
        out
    };
    let lin = net("lin.dwn", &[]);
    let mw = net("mw.dwn", &["--base", "modal-warping"]);
    let read = |p: &Path| deepwarp_learn::net::NetFile::read(p).unwrap();
    let (fl, fm) = (read(&lin), read(&mw));
    use deepwarp_learn::net::CorrectionBase;
    assert_eq!(fl.base, CorrectionBase::Linear);
    assert_eq!(fm.base, CorrectionBase::ModalWarping);
    assert_ne!(fl.layers, fm.layers, "trained on other targets");
    let meta = String::from_utf8(fm.metadata.clone()).unwrap();
    assert!(meta.contains("\"base\":\"modal-warping\""), "{meta}");
    let (out, json) = compare_tiny(t.path(), &mw, &["--modes", "6"]);
    assert_ok(&out);
    let v = common::json(Path::new(&json));
    for method in ["deepwarp", "deepwarp_modal"] {
        assert_eq!(v["warping_converged"][method], true, "{method}");
    }
    let e = &v["relative_error"];
    let (host, rt) = (
        e["deepwarp_modal"].as_f64().unwrap(),
        e["deepwarp_runtime"].as_f64().unwrap(),
    );
    assert!(
        (host - rt).abs() <= 1e-3 * host.max(1e-3),
        "host {host} vs runtime {rt}"
    );
}

/// `compare` on the tiny data's beam (`dir/b.msh`) with `net` under one held-out gravity load,
/// writing `dir/c.json` (removed first): the output and the JSON's path.
fn compare_tiny(dir: &Path, net: &Path, extra: &[&str]) -> (std::process::Output, PathBuf) {
    let mesh = dir.join("b.msh").to_string_lossy().into_owned();
    let json = dir.join("c.json");
    let _ = std::fs::remove_file(&json);
    let mut a = vec![
        "compare",
        "--mesh",
        &mesh,
        "--material",
        "neo-hookean",
        "--young",
        "1e5",
        "--poisson",
        "0.3",
        "--fix",
        "x<=0.001",
        "--load",
        "gravity:0.3,-0.5,0.2",
        "--net",
        net.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ];
    a.extend(extra);
    (deepwarp(&a), json)
}
