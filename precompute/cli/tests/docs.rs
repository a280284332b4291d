//! The user docs against the code: README.md and docs/integration.md show only code that runs.
//!
//! - Every ```rust block of the two pages is one of the snippets below, word for word, between
//!   a `// snippet NAME` and an `// end snippet` line; each test runs its snippet on the
//!   shipped asset (`include_bytes!("scene.dwa")` in the docs is `include_bytes!(asset_path!())`
//!   here). A snippet may use what its test sets up before it (`path`, `bytes`, `model`,
//!   `prepared`, `state`, `words`, `u`), as the page's prose says.
//! - Every line of a ```c, ```cpp or ```cmake block is a line of the example or test it
//!   quotes (`runtime/ffi/examples/step.c`, `runtime/ffi/tests/cpp/`), which `ffi_c.rs` builds
//!   and runs.
//! - Every return code `#define`d by `runtime/ffi/include/deepwarp.h` and every `LoadError` and
//!   `StepError` variant the C ABI maps (`runtime/ffi/src/codes.rs`) has a row in the error
//!   table of docs/integration.md.
//! - The memory figures docs/integration.md quotes for the shipped asset are its sizes, and
//!   `deepwarp --help` opens with what the tool does.

mod common;

use common::*;
use deepwarp_runtime::{LoadError, Model, OwnedModel, Prepared, State};
use std::error::Error;
use std::path::{Path, PathBuf};

type TestResult = Result<(), Box<dyn Error>>;

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn read(rel: &str) -> String {
    std::fs::read_to_string(workspace().join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

fn shipped() -> PathBuf {
    workspace().join("fixtures/assets/beam-neo-hookean.dwa")
}

/// The fenced blocks of `lang` in a Markdown text, each without its fences.
fn blocks(text: &str, lang: &str) -> Vec<String> {
    let open = format!("```{lang}");
    let mut out = Vec::new();
    let mut current: Option<String> = None;
    for line in text.lines() {
        match &mut current {
            None if line.trim_end() == open => current = Some(String::new()),
            Some(block) if line.trim_end() == "```" => {
                out.push(std::mem::take(block));
                current = None;
            }
            Some(block) => {
                block.push_str(line);
                block.push('\n');
            }
            None => {}
        }
    }
    out
}

/// The snippets of this file: name and text, dedented to the marker's column, the asset path
/// written as the docs write it.
fn snippets() -> Vec<(String, String)> {
    let source = read("precompute/cli/tests/docs.rs");
    let mut out = Vec::new();
    let mut current: Option<(String, usize, String)> = None;
    for line in source.lines() {
        let trimmed = line.trim_start();
        if let Some((name, indent, text)) = &mut current {
            if trimmed == "// end snippet" {
                out.push((std::mem::take(name), std::mem::take(text)));
                current = None;
            } else {
                text.push_str(line.get(*indent..).unwrap_or("").trim_end());
                text.push('\n');
            }
        } else if let Some(name) = trimmed.strip_prefix("// snippet ") {
            current = Some((name.to_string(), line.len() - trimmed.len(), String::new()));
        }
    }
    out.into_iter()
        .map(|(n, t)| {
            (
                n,
                t.replace(
                    "include_bytes!(asset_path!())",
                    "include_bytes!(\"scene.dwa\")",
                ),
            )
        })
        .collect()
}

/// The shipped asset, as `include_bytes!` sees it from this file.
macro_rules! asset_path {
    () => {
        "../../../fixtures/assets/beam-neo-hookean.dwa"
    };
}

#[test]
fn every_rust_block_of_the_docs_is_a_snippet_here() {
    let snippets = snippets();
    assert!(snippets.len() >= 8, "{} snippets", snippets.len());
    let mut used = vec![false; snippets.len()];
    for page in ["README.md", "docs/integration.md"] {
        let text = read(page);
        let found = blocks(&text, "rust");
        assert!(!found.is_empty(), "{page} has no Rust block");
        for block in found {
            match snippets.iter().position(|(_, s)| *s == block) {
                Some(k) => used[k] = true,
                None => panic!(
                    "this Rust block of {page} is not a snippet of precompute/cli/tests/docs.rs \
                     (copy it there between `// snippet NAME` and `// end snippet`):\n{block}"
                ),
            }
        }
    }
    for ((name, _), used) in snippets.iter().zip(used) {
        assert!(used, "snippet {name} appears in no page");
    }
}

#[test]
fn every_c_and_cpp_line_of_the_docs_is_in_the_file_it_quotes() {
    let c = read("runtime/ffi/examples/step.c");
    let cpp = read("runtime/ffi/tests/cpp/step.cpp");
    let cmake = read("runtime/ffi/tests/cpp/CMakeLists.txt");
    let lines =
        |text: &str| -> Vec<String> { text.lines().map(|l| l.trim().to_string()).collect() };
    for page in ["README.md", "docs/integration.md"] {
        let text = read(page);
        for (lang, source, file) in [
            ("c", &c, "runtime/ffi/examples/step.c"),
            ("cpp", &cpp, "runtime/ffi/tests/cpp/step.cpp"),
            ("cmake", &cmake, "runtime/ffi/tests/cpp/CMakeLists.txt"),
        ] {
            let have = lines(source);
            for block in blocks(&text, lang) {
                for line in block.lines().map(str::trim).filter(|l| !l.is_empty()) {
                    assert!(
                        have.iter().any(|h| h == line),
                        "{page}: the {lang} line `{line}` is not in {file}"
                    );
                }
            }
        }
    }
}

/// docs/integration.md's error table, header to last row.
fn error_table() -> String {
    let text = read("docs/integration.md");
    let start = text.find("| C code | Rust |").expect("the error table");
    let rest = &text[start..];
    let end = rest.find("\n\n").unwrap_or(rest.len());
    rest[..end].to_string()
}

#[test]
fn the_error_table_has_every_code_and_variant() {
    let table = error_table();
    let header = read("runtime/ffi/include/deepwarp.h");
    let mut codes = 0;
    for line in header.lines() {
        let Some(rest) = line.strip_prefix("#define DW_") else {
            continue;
        };
        let name = format!("DW_{}", rest.split_whitespace().next().unwrap());
        if !(name.starts_with("DW_E_") || name == "DW_OK") {
            continue;
        }
        let value = rest
            .split_whitespace()
            .nth(1)
            .unwrap()
            .trim_matches(|c| c == '(' || c == ')');
        let row = format!("| `{name}` ({value}) |");
        assert!(
            table.contains(&row),
            "docs/integration.md's error table lacks the row of {name} ({value})"
        );
        codes += 1;
    }
    assert!(codes >= 45, "{codes} codes in deepwarp.h");
    let map = read("runtime/ffi/src/codes.rs");
    let mut variants = 0;
    for kind in ["LoadError::", "StepError::"] {
        for piece in map.split(kind).skip(1) {
            let name: String = piece
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric())
                .collect();
            if name.is_empty() {
                continue;
            }
            assert!(
                table.contains(&format!("`{kind}{name}")),
                "docs/integration.md's error table lacks {kind}{name}"
            );
            variants += 1;
        }
    }
    assert!(variants >= 38, "{variants} variants named in codes.rs");
}

/// `n` with a comma every three digits, as the docs write numbers.
fn thousands(n: usize) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (k, d) in digits.chars().enumerate() {
        if k > 0 && (digits.len() - k).is_multiple_of(3) {
            out.push(',');
        }
        out.push(d);
    }
    out
}

#[test]
fn the_memory_figures_are_the_shipped_assets() {
    let bytes = std::fs::read(shipped()).unwrap();
    let owned = OwnedModel::from_bytes(&bytes).unwrap();
    let model = owned.model();
    let (state, prepared) = (model.state_len(), model.prepared_len());
    let text = read("docs/integration.md");
    let section = &text[text.find("## Sizing memory").unwrap()..text.find("## Errors").unwrap()];
    // The C ABI's sizes (runtime/ffi/src/instance.rs): a 16-byte head before a shared state's
    // words and before a prepared's; an inline state is both word sets, no head.
    let figures = [
        ("the asset", bytes.len()),
        ("state_len words", state),
        ("prepared_len words", prepared),
        ("4 * prepared_len", 4 * prepared),
        ("4 * state_len", 4 * state),
        ("dw_prepared_size", 16 + 4 * prepared),
        ("dw_shared_state_size", 16 + 4 * state),
        ("dw_state_size", 4 * (state + prepared)),
        ("output_len", model.output_len()),
    ];
    for (what, n) in figures {
        assert!(
            section.contains(&thousands(n)),
            "docs/integration.md's memory section lacks {what} = {}",
            thousands(n)
        );
    }
    assert!(section.contains(&format!(
        "bytes inline {} shared {} prepared {}",
        4 * (state + prepared),
        16 + 4 * state,
        16 + 4 * prepared
    )));
}

#[test]
fn readme_rust() -> TestResult {
    // snippet readme
    use deepwarp_runtime::{Aligned, Load, Model, Prepared, State};
    static ASSET: &Aligned<[u8]> = &Aligned(*include_bytes!(asset_path!())); // from `deepwarp build`
    let model = Model::from_bytes(&ASSET.0)?; // validates, copies nothing
    let mut shared = vec![0.0f32; model.prepared_len()]; // once per model
    let prepared = Prepared::new(&model, &mut shared)?; // the modal law's plan + widened net weights
    let mut words = vec![0.0f32; model.state_len()]; // per instance
    let mut state = State::new(&model, &prepared, &mut words)?;
    let mut u = vec![0.0f32; model.output_len()]; // 3 per output node
    let gravity = Load::uniform([0.0, -9.81, 0.0]);
    for _frame in 0..600 {
        model.step(&mut state, 1.0 / 60.0, gravity, &mut u)?; // the same cost every frame
    }
    // end snippet
    assert!(u.iter().any(|x| x.abs() > 1e-3), "the beam did not move");
    Ok(())
}

#[test]
fn copy_aligned_loads_bytes_of_any_alignment() -> TestResult {
    let path = shipped();
    // snippet copy-aligned
    use deepwarp_runtime::{Model, copy_aligned};
    let bytes = std::fs::read(path)?; // a Vec<u8>: no alignment promised
    let mut storage = vec![0u8; bytes.len() + 15];
    let model = Model::from_bytes(copy_aligned(&bytes, &mut storage)?)?;
    // end snippet
    assert_eq!(model.mode_count(), 20);
    // The copy is what makes it load: one byte off a 16-byte boundary is refused.
    let mut off = vec![0u8; bytes.len() + 17];
    let start = off.as_ptr().align_offset(16) + 1;
    off[start..start + bytes.len()].copy_from_slice(&bytes);
    let refused = Model::from_bytes(&off[start..start + bytes.len()]).unwrap_err();
    assert_eq!(refused, LoadError::Misaligned);
    Ok(())
}

#[test]
fn owned_model_and_state() -> TestResult {
    let bytes = std::fs::read(shipped())?;
    // snippet owned
    use deepwarp_runtime::{Load, OwnedModel, OwnedState};
    let owned = OwnedModel::from_bytes(&bytes)?; // one aligned copy, validated, and its Prepared
    let (model, prepared) = (owned.model(), owned.prepared());
    let mut body = OwnedState::new(&model, &prepared)?;
    let mut u = vec![0.0f32; model.output_len()];
    let mut state = body.state(&prepared);
    model.step(&mut state, 0.01, Load::uniform([0.0, -9.81, 0.0]), &mut u)?;
    // end snippet
    assert!(u.iter().any(|x| *x != 0.0));
    Ok(())
}

#[test]
fn many_states_of_one_model() -> TestResult {
    let owned = OwnedModel::from_bytes(&std::fs::read(shipped())?)?;
    let (model, prepared) = (owned.model(), owned.prepared());
    // snippet many-states
    use deepwarp_runtime::{Load, State};
    let n = model.state_len();
    let mut words = vec![0.0f32; 100 * n]; // 100 bodies, one block
    let mut bodies = Vec::new();
    for chunk in words.chunks_exact_mut(n) {
        bodies.push(State::new(&model, &prepared, chunk)?);
    }
    let mut u = vec![0.0f32; model.output_len()];
    for (k, body) in bodies.iter_mut().enumerate() {
        let g = -9.81 * (k as f32 + 1.0) / 100.0; // each body its own load
        model.step(body, 1.0 / 60.0, Load::uniform([0.0, g, 0.0]), &mut u)?;
    }
    // end snippet
    let (first, last) = (bodies[0].q()[0], bodies[99].q()[0]);
    assert!(first != 0.0 && last / first > 50.0, "{first} {last}"); // 100 times the load
    Ok(())
}

#[test]
fn a_state_is_saved_and_restored_by_its_words() -> TestResult {
    let owned = OwnedModel::from_bytes(&std::fs::read(shipped())?)?;
    let (model, prepared) = (owned.model(), owned.prepared());
    let mut words = vec![0.0f32; model.state_len()];
    let mut u = vec![0.0f32; model.output_len()];
    {
        let mut state = State::new(&model, &prepared, &mut words)?;
        for _ in 0..10 {
            let load = deepwarp_runtime::Load::uniform([0.0, -9.81, 0.0]);
            model.step(&mut state, 0.01, load, &mut u)?;
        }
    }
    // snippet save-restore
    use deepwarp_runtime::{Load, State};
    let load = Load::uniform([0.0, -9.81, 0.0]);
    let saved = words.clone(); // the state is its words: a copy saves it
    let mut state = State::attach(&model, &prepared, &mut words)?; // O(1): the header checked
    model.step(&mut state, 0.01, load, &mut u)?;
    let after = u.clone();
    words.copy_from_slice(&saved); // and a copy back restores it
    let mut state = State::resume(&model, &prepared, &mut words)?; // every value checked
    model.step(&mut state, 0.01, load, &mut u)?;
    assert_eq!(u, after); // the same step again, bit for bit
    // end snippet
    Ok(())
}

#[test]
fn two_threads_step_one_body_as_step_does() -> TestResult {
    let owned = OwnedModel::from_bytes(&std::fs::read(shipped())?)?;
    let (model, prepared) = (owned.model(), owned.prepared());
    let load = deepwarp_runtime::Load::uniform([0.0, -9.81, 0.0]);
    let (mut words, mut reference) = (
        vec![0.0f32; model.state_len()],
        vec![0.0f32; model.state_len()],
    );
    let mut expected = vec![0.0f32; model.output_len()];
    let mut u = vec![0.0f32; model.output_len()];
    let mut other = State::new(&model, &prepared, &mut reference)?;
    let mut state = State::new(&model, &prepared, &mut words)?;
    // Two steps apart first, so that the one below starts from a moving, warped pose.
    for _ in 0..2 {
        model.step(&mut other, 1.0 / 60.0, load, &mut expected)?;
        model.step(&mut state, 1.0 / 60.0, load, &mut u)?;
    }
    model.step(&mut other, 1.0 / 60.0, load, &mut expected)?;
    assert!(model.keeps_linear_displacements());
    // snippet threads
    use deepwarp_runtime::{Load, StepError};
    let mut force = vec![0.0f32; model.mode_count()];
    model.project(&mut state, &Load::uniform([0.0, -9.81, 0.0]), &mut force)?;
    model.integrate(&mut state, 1.0 / 60.0, &force)?;
    if model.keeps_linear_displacements() {
        let (row_q, stored) = state.reconstruct_parts();
        let (n, half) = (model.stored_node_count(), model.stored_node_count() / 2);
        let (a, b) = stored.split_at_mut(3 * half);
        std::thread::scope(|s| -> Result<(), StepError> {
            let first = s.spawn(|| model.reconstruct(row_q, 0..half, a));
            model.reconstruct(row_q, half..n, b)?;
            first.join().expect("the runtime does not panic")
        })?; // every stored node's ũ is written before any correction starts
    }
    let state = &state; // the last stage reads the state only
    let (n, half) = (model.output_node_count(), model.output_node_count() / 2);
    let (lo, hi) = u.split_at_mut(3 * half);
    std::thread::scope(|s| -> Result<(), StepError> {
        let first = s.spawn(|| model.reconstruct_correct(state, 0..half, lo));
        model.reconstruct_correct(state, half..n, hi)?;
        first.join().expect("the runtime does not panic")
    })?;
    // end snippet
    assert_eq!(
        u, expected,
        "the stages on two threads give Model::step's output"
    );
    assert_eq!(state.q(), other.q());
    Ok(())
}

#[test]
fn the_render_mesh_into_an_interleaved_vertex_buffer() -> TestResult {
    let t = Tmp::new();
    let ws = workspace();
    let asset = t.s("render.dwa");
    let path = |rel: &str| ws.join(rel).to_str().unwrap().to_string();
    assert_ok(&deepwarp(&[
        "build",
        "--mesh",
        &path("fixtures/meshes/beam.msh"),
        "--young",
        "1e5",
        "--poisson",
        "0.3",
        "--fix",
        "x<=0.001",
        "--material",
        "neo-hookean",
        "--modes",
        "20",
        "--warping",
        "--net",
        &path("fixtures/nets/neo-hookean.dwn"),
        "--render-mesh",
        &path("fixtures/render/beam-fine.obj"),
        "-o",
        &asset,
    ]));
    let owned = OwnedModel::from_bytes(&std::fs::read(&asset)?)?;
    let (model, prepared) = (owned.model(), owned.prepared());
    let mut words = vec![0.0f32; model.state_len()];
    let mut state = State::new(&model, &prepared, &mut words)?;
    let mut u = vec![0.0f32; model.output_len()];
    for _ in 0..20 {
        let load = deepwarp_runtime::Load::uniform([0.0, -9.81, 0.0]);
        model.step(&mut state, 0.01, load, &mut u)?;
    }
    // snippet render
    let stride = 8; // floats per vertex in the engine's buffer: xyz, normal, uv
    let count = model.render_vertex_count();
    let mut vertices = vec![0.0f32; count * stride];
    model.render_positions(&u, &mut vertices, stride)?; // xyz of each vertex; the other floats untouched
    let mut normals = vec![0.0f32; 3 * count];
    model.render_normals(&vertices, stride, &mut normals, 3)?; // area-weighted unit normals
    for (k, n) in normals.chunks_exact(3).enumerate() {
        vertices[k * stride + 3..k * stride + 6].copy_from_slice(n); // beside its xyz
    }
    let indices: &[u32] = model.render_triangles(); // 3 per triangle, counter-clockwise from outside
    // end snippet
    assert!(count > 1000);
    assert_eq!(
        indices.len(),
        3 * model.render_mesh().unwrap().triangle_count()
    );
    let unit = vertices
        .chunks_exact(stride)
        .filter(|v| ((v[3] * v[3] + v[4] * v[4] + v[5] * v[5]).sqrt() - 1.0).abs() < 1e-4)
        .count();
    assert!(
        unit > count * 9 / 10,
        "{unit} of {count} normals are unit vectors"
    );
    assert!(
        vertices
            .chunks_exact(stride)
            .all(|v| v[6] == 0.0 && v[7] == 0.0)
    );
    Ok(())
}

#[test]
fn memory_sizes_of_an_asset() -> TestResult {
    // snippet sizes
    use deepwarp_runtime::{Aligned, Model};
    static ASSET: &Aligned<[u8]> = &Aligned(*include_bytes!(asset_path!()));
    let model = Model::from_bytes(&ASSET.0)?;
    println!(
        "asset {} bytes, prepared {} bytes once, state {} bytes per body, output {} floats",
        ASSET.0.len(),
        4 * model.prepared_len(),
        4 * model.state_len(),
        model.output_len()
    );
    // end snippet
    Ok(())
}

/// The guide's table: a `Model` and a `Prepared` are shared across threads, a `State` moves
/// to one (and is read by several in the last stage).
#[test]
fn model_prepared_and_state_cross_threads_as_the_guide_says() {
    fn shared<T: Copy + Send + Sync>() {}
    fn sent<T: Send + Sync>() {}
    shared::<Model<'static>>();
    shared::<Prepared<'static>>();
    sent::<State<'static>>();
}

/// `deepwarp --help` (and `-h`) opens with what the tool does for its user, not with how the
/// crate is built, and names the subcommands the docs use.
#[test]
fn help_opens_with_what_the_tool_does() {
    for flag in ["--help", "-h"] {
        let out = deepwarp(&[flag]);
        assert_ok(&out);
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            text.starts_with("Build a DeepWarp scene asset from a tetrahedral mesh and measure it"),
            "{text}"
        );
        for command in ["mesh", "build", "play", "bench", "train", "eval"] {
            assert!(
                text.contains(&format!("\n  {command} ")),
                "{flag}: {command}: {text}"
            );
        }
    }
}
