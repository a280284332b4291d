//! The runtime's fast tanh over every non-negative f32 up to its clamp (1.09e9 inputs; beyond
//! 9 the value is constant): the largest absolute error against f64 tanh, and monotonicity
//! between neighbouring inputs. About 40 s in release, so ignored by default:
//! `cargo test --release -p deepwarp-tests --test runtime_tanh -- --ignored --nocapture`
//! (measured 1.62e-7, the number in `runtime/src/net/activation.rs` and docs/benchmarks.md).

use deepwarp_runtime::net::tanh;

#[test]
#[ignore]
fn exhaustive_over_every_f32() {
    let (mut worst, mut at) = (0.0f64, 0.0f32);
    let mut prev = 0.0f32;
    for bits in 0..=9.0f32.to_bits() {
        let x = f32::from_bits(bits);
        let t = tanh(x);
        assert!(t >= prev, "not monotone at {x}");
        prev = t;
        let e = (f64::from(t) - f64::from(x).tanh()).abs();
        if e > worst {
            (worst, at) = (e, x);
        }
    }
    let e = (f64::from(tanh(f32::MAX)) - 1.0).abs();
    if e > worst {
        (worst, at) = (e, f32::MAX);
    }
    println!("fast tanh, every f32: max abs error {worst:.3e} at x = {at}");
    assert!(worst < 2e-6, "max abs error {worst:e} at {at}");
}
