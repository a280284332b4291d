//! Region selectors: conjunctions of coordinate bounds in mesh units, such as `x<=0.001` or
//! `x>=0.999&y>0` (ARCHITECTURE.md, "Contracts that tests rely on").
//!
//! A region picks nodes by their rest position. Comparisons are exact: the caller writes the
//! tolerance into the bound (`x<=0.001` for the face x = 0 of a mesh in metres).

use std::fmt;
use std::str::FromStr;

/// A region string that does not parse.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid region '{input}': {reason}")]
pub struct RegionError {
    /// The whole region string.
    pub input: String,
    /// What is wrong with it.
    pub reason: String,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Op {
    Le,
    Lt,
    Ge,
    Gt,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Bound {
    axis: usize,
    op: Op,
    value: f64,
}

/// A conjunction of coordinate bounds.
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    text: String,
    bounds: Vec<Bound>,
}

impl Region {
    /// Whether a rest position lies in the region (every bound holds).
    pub fn contains(&self, p: [f64; 3]) -> bool {
        self.bounds.iter().all(|b| {
            let x = p[b.axis];
            match b.op {
                Op::Le => x <= b.value,
                Op::Lt => x < b.value,
                Op::Ge => x >= b.value,
                Op::Gt => x > b.value,
            }
        })
    }

    /// Indices of the nodes whose rest positions lie in the region.
    pub fn select(&self, nodes: &[[f64; 3]]) -> Vec<usize> {
        (0..nodes.len())
            .filter(|&i| self.contains(nodes[i]))
            .collect()
    }

    /// The text the region was parsed from.
    pub fn as_str(&self) -> &str {
        &self.text
    }
}

impl fmt::Display for Region {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

impl FromStr for Region {
    type Err = RegionError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let err = |reason: String| RegionError {
            input: s.to_string(),
            reason,
        };
        if s.trim().is_empty() {
            return Err(err("empty region".into()));
        }
        let mut bounds = Vec::new();
        for term in s.split('&') {
            let term = term.trim();
            let mut chars = term.chars();
            let axis = match chars.next() {
                Some('x' | 'X') => 0,
                Some('y' | 'Y') => 1,
                Some('z' | 'Z') => 2,
                _ => return Err(err(format!("term '{term}' must start with x, y or z"))),
            };
            let rest = chars.as_str().trim_start();
            let (op, value) = if let Some(v) = rest.strip_prefix("<=") {
                (Op::Le, v)
            } else if let Some(v) = rest.strip_prefix(">=") {
                (Op::Ge, v)
            } else if let Some(v) = rest.strip_prefix('<') {
                (Op::Lt, v)
            } else if let Some(v) = rest.strip_prefix('>') {
                (Op::Gt, v)
            } else {
                return Err(err(format!(
                    "term '{term}' needs a comparison <=, <, >= or >"
                )));
            };
            let value: f64 = value.trim().parse().map_err(|_| {
                err(format!(
                    "'{}' in term '{term}' is not a number",
                    value.trim()
                ))
            })?;
            if !value.is_finite() {
                return Err(err(format!("bound in term '{term}' is not finite")));
            }
            bounds.push(Bound { axis, op, value });
        }
        Ok(Self {
            text: s.to_string(),
            bounds,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_conjunctions() {
        let r: Region = "x>=0.999&y>0".parse().unwrap();
        assert!(r.contains([1.0, 0.5, 0.0]));
        assert!(!r.contains([1.0, 0.0, 0.0]), "y>0 is strict");
        assert!(!r.contains([0.5, 0.5, 0.0]));
        let r: Region = " x <= 1e-3 ".parse().unwrap();
        assert!(r.contains([0.0, 9.0, 9.0]) && r.contains([0.001, 0.0, 0.0]));
        assert!(!r.contains([0.0011, 0.0, 0.0]));
        let r: Region = "z<2".parse().unwrap();
        assert_eq!(r.select(&[[0.0, 0.0, 1.0], [0.0, 0.0, 2.0]]), vec![0]);
    }

    #[test]
    fn rejects_bad_regions() {
        for bad in [
            "",
            "w<1",
            "x=1",
            "x<=",
            "x<=abc",
            "x<=1&",
            "x<=nan",
            "x>=inf",
            "x<=1&&y>0",
        ] {
            let e = bad.parse::<Region>().unwrap_err();
            assert!(e.to_string().contains("invalid region"), "{bad}: {e}");
        }
    }

    mod properties {
        use super::super::*;
        use proptest::prelude::*;

        /// One bound as text, with how it judges a coordinate.
        fn term() -> impl Strategy<Value = (String, usize, &'static str, f64)> {
            (
                0usize..3,
                prop::sample::select(vec!["<=", "<", ">=", ">"]),
                prop::num::f64::NORMAL | prop::num::f64::ZERO | prop::num::f64::SUBNORMAL,
                prop::sample::select(vec!["", " "]),
            )
                .prop_map(|(axis, op, value, pad)| {
                    let name = ["x", "y", "z"][axis];
                    (
                        format!("{pad}{name}{pad}{op}{pad}{value}{pad}"),
                        axis,
                        op,
                        value,
                    )
                })
        }

        fn holds(op: &str, x: f64, value: f64) -> bool {
            match op {
                "<=" => x <= value,
                "<" => x < value,
                ">=" => x >= value,
                _ => x > value,
            }
        }

        proptest! {
            #![proptest_config(ProptestConfig::with_cases(256))]

            /// Any text parses or is refused with an error naming the whole input; nothing panics.
            #[test]
            fn any_text_parses_or_is_refused(s in "\\PC{0,24}|[xyzXYZ<>=&.0-9eE+ -]{0,24}") {
                match s.parse::<Region>() {
                    Ok(r) => prop_assert_eq!(r.as_str(), s.as_str()),
                    Err(e) => prop_assert_eq!(e.input, s),
                }
            }

            /// A conjunction of printed bounds parses back to itself (the same text) and
            /// selects exactly the points every bound admits.
            #[test]
            fn printed_bounds_round_trip(
                terms in prop::collection::vec(term(), 1..5),
                points in prop::collection::vec(prop::array::uniform3(-1e3f64..1e3), 1..8),
            ) {
                let text = terms.iter().map(|t| t.0.as_str()).collect::<Vec<_>>().join("&");
                let region: Region = text.parse().unwrap();
                prop_assert_eq!(region.to_string(), text.clone());
                prop_assert_eq!(&region, &region.to_string().parse::<Region>().unwrap());
                for p in &points {
                    let want = terms.iter().all(|(_, axis, op, value)| holds(op, p[*axis], *value));
                    prop_assert_eq!(region.contains(*p), want, "{} at {:?}", text, p);
                }
            }
        }
    }
}
