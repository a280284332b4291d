//! The runtime's validating `Load` constructors (`Load::directional`, `Load::circular`,
//! `Circular::new`) on arbitrary input: any non-finite number is refused as
//! `StepError::NonFiniteLoad`, and any finite input gives a load or a clean refusal — never a
//! panic.

use deepwarp_runtime::{Circular, Load, StepError};
use proptest::prelude::*;

/// Any finite f32, zero and subnormals included.
fn finite() -> impl Strategy<Value = f32> {
    prop::num::f32::NORMAL | prop::num::f32::SUBNORMAL | prop::num::f32::ZERO
}

/// Any f32 at all, NaN and the infinities included.
fn any_f32() -> impl Strategy<Value = f32> {
    prop::num::f32::ANY
}

fn finite3() -> impl Strategy<Value = [f32; 3]> {
    prop::array::uniform3(finite())
}

/// Three numbers with at least one non-finite, at a random position.
fn non_finite3() -> impl Strategy<Value = [f32; 3]> {
    (
        prop::array::uniform3(any_f32()),
        0usize..3,
        prop::sample::select(vec![f32::NAN, f32::INFINITY, f32::NEG_INFINITY]),
    )
        .prop_map(|(mut v, at, bad)| {
            v[at] = bad;
            v
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn directional_accepts_finite_or_refuses_cleanly(d in finite3(), m in finite()) {
        match Load::directional(d, m) {
            Ok(load) => prop_assert!(
                load.forces.is_none() && load.acceleration.iter().all(|x| x.is_finite())
            ),
            Err(e) => prop_assert!(
                e == StepError::ZeroDirection || e == StepError::NonFiniteLoad,
                "{e:?}"
            ),
        }
    }

    #[test]
    fn directional_refuses_non_finite(d in non_finite3(), m in any_f32(), bad_magnitude in any::<bool>()) {
        let (d, m) = if bad_magnitude { ([1.0, 0.0, 0.0], f32::NAN) } else { (d, m) };
        prop_assert_eq!(Load::directional(d, m), Err(StepError::NonFiniteLoad));
    }

    #[test]
    fn circular_accepts_finite_or_refuses_cleanly(a in finite3(), p in finite3(), m in finite()) {
        match Circular::new(a, p, m) {
            Ok(c) => {
                let n: f32 = c.axis().iter().map(|x| x * x).sum::<f32>().sqrt();
                prop_assert!((n - 1.0).abs() < 1e-5, "axis length {n}");
                prop_assert_eq!((c.point(), c.magnitude()), (p, m));
                prop_assert_eq!(Load::circular(a, p, m).map(|l| l.circular), Ok(Some(c)));
            }
            Err(e) => {
                prop_assert_eq!(e, StepError::ZeroAxis);
                prop_assert_eq!(Load::circular(a, p, m), Err(StepError::ZeroAxis));
            }
        }
    }

    #[test]
    fn circular_refuses_non_finite(bad in non_finite3(), good in finite3(), slot in 0usize..3) {
        let (a, p, m) = match slot {
            0 => (bad, good, 1.0),
            1 => (good, bad, 1.0),
            _ => (good, good, bad[0] + bad[1] + bad[2]),
        };
        prop_assert_eq!(Circular::new(a, p, m), Err(StepError::NonFiniteLoad));
        prop_assert_eq!(Load::circular(a, p, m), Err(StepError::NonFiniteLoad));
    }
}

/// `Load::directional` divides the magnitude by the direction's length: a tiny direction with
/// a huge magnitude (here 1.1e-11 and 1.06e38, both finite) overflows the quotient, and the
/// load it accepted held `[NaN, inf, NaN]` (0 · inf in the unused axes). A finite input must
/// give a finite load or a refusal. Found by `directional_accepts_finite_or_refuses_cleanly`;
/// fixed by scaling with the unit direction and checking the product.
#[test]
fn directional_never_accepts_an_overflowing_quotient() {
    match Load::directional([0.0, 1.124_657_5e-11, 0.0], 1.055_916_6e38) {
        Ok(load) => assert!(
            load.acceleration.iter().all(|x| x.is_finite()),
            "{:?}",
            load.acceleration
        ),
        Err(e) => assert_eq!(e, StepError::NonFiniteLoad),
    }
}
