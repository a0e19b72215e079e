//! The naming rule of the variables of every FMU this project builds, so that an importer
//! that turns dotted names into records (Modelica wrappers, SSP tools, `structured`
//! naming in FMI 2.0 section 2.2.9) can build one record per prefix:
//!
//! 1. **No name is both a leaf and a prefix**: if `a.b` is a variable, no variable is
//!    called `a` (a record `a` cannot also be a Boolean).
//! 2. **One causality per prefix**: every variable whose name starts with `a.` (at any
//!    depth: `a.b.` too) has the same causality, so a record holds only inputs, only
//!    outputs or only parameters, never a mix an importer would have to split.
//!
//! Names without a dot are the FMU's own top level, which holds every causality anyway.

use crate::variable::{Causality, Variable};

/// The prefixes of a dotted name, shortest first: `a.b.c` gives `a`, `a.b`.
fn prefixes(name: &str) -> impl Iterator<Item = &str> {
    name.match_indices('.').map(move |(i, _)| &name[..i])
}

/// Checks both rules; the error names the variables that break one.
pub fn check_naming(variables: &[Variable]) -> Result<(), String> {
    let mut causality_of_prefix: Vec<(&str, Causality, &str)> = Vec::new();
    for v in variables {
        if v.name.split('.').any(str::is_empty) {
            return Err(format!("{}: empty part in a dotted name", v.name));
        }
        for prefix in prefixes(&v.name) {
            if let Some(leaf) = variables.iter().find(|w| w.name == prefix) {
                return Err(format!("{} is a variable and the prefix of {}", leaf.name, v.name));
            }
            match causality_of_prefix.iter().find(|(p, _, _)| *p == prefix) {
                Some((_, c, first)) if *c != v.causality => {
                    return Err(format!(
                        "prefix {prefix}. mixes causalities: {first} is {c:?}, {} is {:?}",
                        v.name, v.causality
                    ))
                }
                Some(_) => {}
                None => causality_of_prefix.push((prefix, v.causality, &v.name)),
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vars(rows: &[(&str, Causality)]) -> Vec<Variable> {
        rows.iter()
            .enumerate()
            .map(|(i, &(name, causality))| {
                let mut v = Variable::real(i as u32, name, "x");
                v.causality = causality;
                v
            })
            .collect()
    }

    #[test]
    fn the_two_rules() {
        use Causality::*;
        assert_eq!(check_naming(&vars(&[("piston.x", Output), ("piston.v", Output), ("mode", Output)])), Ok(()));
        assert_eq!(check_naming(&vars(&[("a.b.c", Parameter), ("a.d", Parameter), ("e", Input)])), Ok(()));
        let e = check_naming(&vars(&[("inPosition", Output), ("inPosition.holdTime", Parameter)])).unwrap_err();
        assert_eq!(e, "inPosition is a variable and the prefix of inPosition.holdTime");
        let e = check_naming(&vars(&[("target.x", Input), ("target.tolerance", Parameter)])).unwrap_err();
        assert!(e.starts_with("prefix target. mixes causalities"), "{e}");
        let e = check_naming(&vars(&[("a.b.c", Parameter), ("a.b.d", Output)])).unwrap_err();
        assert!(e.contains("prefix a. mixes"), "{e}");
        assert!(check_naming(&vars(&[("a..b", Output)])).is_err());
    }
}
