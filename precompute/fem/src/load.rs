//! Load specifications (ARCHITECTURE.md, "Contracts that tests rely on"):
//! - `gravity:GX,GY,GZ` — a uniform acceleration g, applied as the body force f_i = m_i g on the
//!   lumped mass of every node;
//! - `nodes:REGION:FX,FY,FZ` — a total force F shared equally by the nodes in REGION.
//!
//! Several loads add up. Forces on anchored DOFs are assembled too; the solvers ignore them.

use crate::region::{Region, RegionError};
use std::str::FromStr;

/// A load string that does not parse, or a load that selects nothing.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LoadError {
    /// Malformed load text.
    #[error("invalid load '{input}': {reason}")]
    Parse {
        /// The whole load string.
        input: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The region inside a `nodes:` load does not parse.
    #[error("invalid load: {0}")]
    Region(#[from] RegionError),
    /// A `nodes:` load whose region contains no node.
    #[error("load region '{0}' matches no node")]
    EmptyRegion(String),
}

/// One load term.
#[derive(Debug, Clone, PartialEq)]
pub enum Load {
    /// A uniform acceleration (m/s² in mesh units), f_i = m_i g.
    Gravity([f64; 3]),
    /// A total force shared equally by the nodes of a region.
    Nodes {
        /// Which nodes carry it.
        region: Region,
        /// The total force.
        force: [f64; 3],
    },
}

impl std::fmt::Display for Load {
    /// The load as the CLI spells it (`gravity:GX,GY,GZ`, `nodes:REGION:FX,FY,FZ`), which
    /// parses back to the same load.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Load::Gravity([x, y, z]) => write!(f, "gravity:{x},{y},{z}"),
            Load::Nodes {
                region,
                force: [x, y, z],
            } => write!(f, "nodes:{region}:{x},{y},{z}"),
        }
    }
}

fn parse_vec3(input: &str, text: &str) -> Result<[f64; 3], LoadError> {
    let err = |reason: String| LoadError::Parse {
        input: input.to_string(),
        reason,
    };
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(err(format!(
            "'{text}' must be three comma-separated numbers"
        )));
    }
    let mut v = [0.0_f64; 3];
    for (k, p) in parts.iter().enumerate() {
        v[k] = p
            .parse()
            .map_err(|_| err(format!("'{p}' is not a number")))?;
        if !v[k].is_finite() {
            return Err(err(format!("component '{p}' is not finite")));
        }
    }
    Ok(v)
}

impl FromStr for Load {
    type Err = LoadError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let err = |reason: &str| LoadError::Parse {
            input: s.to_string(),
            reason: reason.to_string(),
        };
        if let Some(rest) = s.strip_prefix("gravity:") {
            return Ok(Load::Gravity(parse_vec3(s, rest)?));
        }
        if let Some(rest) = s.strip_prefix("nodes:") {
            let (region, force) = rest
                .rsplit_once(':')
                .ok_or_else(|| err("expected nodes:REGION:FX,FY,FZ"))?;
            let region: Region = region.parse()?;
            return Ok(Load::Nodes {
                region,
                force: parse_vec3(s, force)?,
            });
        }
        Err(err("expected gravity:GX,GY,GZ or nodes:REGION:FX,FY,FZ"))
    }
}

impl Load {
    /// Add this load's nodal forces (length 3N) into `f`, scaled by `scale`.
    ///
    /// # Errors
    /// [`LoadError::EmptyRegion`] if a `nodes:` region contains no node.
    ///
    /// # Panics
    /// If `mass` or `f` do not match the node count.
    pub fn add_to(
        &self,
        nodes: &[[f64; 3]],
        mass: &[f64],
        scale: f64,
        f: &mut [f64],
    ) -> Result<(), LoadError> {
        assert_eq!(mass.len(), nodes.len());
        assert_eq!(f.len(), 3 * nodes.len());
        match self {
            Load::Gravity(g) => {
                for (i, m) in mass.iter().enumerate() {
                    for k in 0..3 {
                        f[3 * i + k] += scale * m * g[k];
                    }
                }
            }
            Load::Nodes { region, force } => {
                let sel = region.select(nodes);
                if sel.is_empty() {
                    return Err(LoadError::EmptyRegion(region.to_string()));
                }
                let share = scale / sel.len() as f64;
                for i in sel {
                    for k in 0..3 {
                        f[3 * i + k] += share * force[k];
                    }
                }
            }
        }
        Ok(())
    }
}

/// The total nodal force vector (length 3N) of several loads.
///
/// # Errors
/// As [`Load::add_to`].
pub fn assemble(loads: &[Load], nodes: &[[f64; 3]], mass: &[f64]) -> Result<Vec<f64>, LoadError> {
    let mut f = vec![0.0; 3 * nodes.len()];
    for l in loads {
        l.add_to(nodes, mass, 1.0, &mut f)?;
    }
    Ok(f)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_parses_back() {
        for text in ["gravity:0,-9.81,0.125", "nodes:x>=5.999:1e-7,-260.5,0"] {
            let load: Load = text.parse().unwrap();
            assert_eq!(load.to_string().parse::<Load>().unwrap(), load, "{text}");
        }
    }

    #[test]
    fn parses_and_assembles() {
        let nodes = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]];
        let mass = [1.0, 2.0, 3.0];
        let loads: Vec<Load> = ["gravity:0,-10,0", "nodes:x>=0.5:4,0,0"]
            .iter()
            .map(|s| s.parse().unwrap())
            .collect();
        let f = assemble(&loads, &nodes, &mass).unwrap();
        assert_eq!(f, vec![0.0, -10.0, 0.0, 2.0, -20.0, 0.0, 2.0, -30.0, 0.0]);
        // The region may itself contain ':'-free conjunctions.
        let l: Load = "nodes:x>=0.5&y<0.5:0,0,1".parse().unwrap();
        let f = assemble(&[l], &nodes, &mass).unwrap();
        assert_eq!(f[5], 1.0);
    }

    #[test]
    fn rejects_bad_loads() {
        for bad in [
            "gravity:0,0",
            "gravity:0,nan,0",
            "gravity:0,inf,0",
            "gravity:a,b,c",
            "nodes:x>1",
            "nodes:q>1:0,0,1",
            "wind:1,2,3",
            "nodes:x>1:1,2,NaN",
        ] {
            let e = bad.parse::<Load>().unwrap_err();
            assert!(e.to_string().contains("invalid load"), "{bad}: {e}");
        }
        let l: Load = "nodes:x>5:0,0,1".parse().unwrap();
        let e = assemble(&[l], &[[0.0; 3]], &[1.0]).unwrap_err();
        assert_eq!(e, LoadError::EmptyRegion("x>5".into()));
    }
}
