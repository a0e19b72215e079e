//! The dependencies of `ModelStructure` checked by perturbation, as an importer reads them
//! from the published XML: an unknown that claims no dependence on a known must not change
//! when that known changes (in Initialization Mode, and at a communication point before the
//! next fmi2DoStep); what did change is returned, so a test can also show that each
//! declared dependency is real.

use model_description::{Value, ValueType};

use fmu::ffi::*;

use crate::harness::{Harness, Instance};
use crate::script::Script;
use crate::standard::{declared_model_structure, declared_variables, Declared, DeclaredUnknown};

/// What changed when one known was perturbed: (known, the unknowns that changed), for every
/// known whose perturbed value the FMU accepted and computed with.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Observed {
    /// In Initialization Mode (knowns: inputs and parameters).
    pub initial: Vec<(String, Vec<String>)>,
    /// At a communication point, before the next step (inputs, and tunable parameters).
    pub step: Vec<(String, Vec<String>)>,
}

impl Observed {
    fn changed<'a>(list: &'a [(String, Vec<String>)], known: &str) -> &'a [String] {
        list.iter().find(|(k, _)| k == known).map_or(&[], |(_, changed)| changed.as_slice())
    }
    /// The unknowns that changed with `known` in Initialization Mode.
    pub fn initial_changes(&self, known: &str) -> &[String] {
        Self::changed(&self.initial, known)
    }
    /// The outputs that changed with `known` at a communication point.
    pub fn step_changes(&self, known: &str) -> &[String] {
        Self::changed(&self.step, known)
    }
}

/// Another value of `v`'s type within its declared range (a master's change of it).
pub fn default_alternative(v: &Declared) -> Option<Value> {
    let start = v.start.as_deref()?;
    let within = |x: f64| v.min.is_none_or(|m| x >= m) && v.max.is_none_or(|m| x <= m);
    Some(match v.value_type {
        ValueType::Boolean => Value::Boolean(start != "true"),
        ValueType::Integer => {
            let i: i32 = start.parse().ok()?;
            Value::Integer([i + 1, i - 1].into_iter().find(|c| within(f64::from(*c)))?)
        }
        ValueType::Real => {
            let x: f64 = start.parse().ok()?;
            let delta = if x == 0.0 { 1e-3 } else { 0.5 * x.abs() };
            Value::Real(
                [x + delta, x - delta, v.max.unwrap_or(x), v.min.unwrap_or(x)]
                    .into_iter()
                    .find(|c| within(*c) && *c != x)?,
            )
        }
        ValueType::String => Value::String(format!("{start}x")),
    })
}

/// The value `v` has in the instance now, and the same declaration with it as start value.
fn current(i: &Instance, v: &Declared) -> Option<(Value, Declared)> {
    let vr = v.value_reference;
    let (value, text) = match v.value_type {
        ValueType::Real => {
            let (s, x) = i.get_real(vr);
            (s == fmi2Status::fmi2OK).then_some(())?;
            (Value::Real(x), format!("{x:?}"))
        }
        ValueType::Integer => {
            let n = i.integer(vr);
            (Value::Integer(n), n.to_string())
        }
        ValueType::Boolean => {
            let b = i.boolean(vr);
            (Value::Boolean(b), b.to_string())
        }
        ValueType::String => return None,
    };
    Some((value, Declared { start: Some(text), ..v.clone() }))
}

/// The bits of each unknown's value, or None if the FMU refuses to compute them now.
fn read(i: &Instance, unknowns: &[(&DeclaredUnknown, &Declared)]) -> Option<Vec<u64>> {
    let mut out = Vec::with_capacity(unknowns.len());
    for (_, v) in unknowns {
        let vr = v.value_reference;
        out.push(match v.value_type {
            ValueType::Real => {
                let (s, x) = i.get_real(vr);
                if s != fmi2Status::fmi2OK {
                    return None;
                }
                x.to_bits()
            }
            ValueType::Integer | ValueType::Boolean => {
                let mut n: fmi2Integer = 0;
                // SAFETY: `i.c` is a live instance of the harness's FMU; one value reference
                // and one integer (fmi2Boolean is an int too).
                let s = unsafe {
                    if v.value_type == ValueType::Integer {
                        (i.h.x.get_integer)(i.c, &vr, 1, &mut n)
                    } else {
                        (i.h.x.get_boolean)(i.c, &vr, 1, &mut n)
                    }
                };
                if s != fmi2Status::fmi2OK {
                    return None;
                }
                n as u32 as u64
            }
            ValueType::String => 0,
        });
    }
    Some(out)
}

/// Sets each known in turn to its alternative, reads the unknowns, asserts that only those
/// whose declaration allows it changed, and sets the known back (after which everything
/// must read as before).
fn perturb(
    i: &Instance,
    what: &str,
    knowns: &[&Declared],
    unknowns: &[(&DeclaredUnknown, &Declared)],
    alternative: &dyn Fn(&Declared) -> Option<Value>,
) -> Vec<(String, Vec<String>)> {
    let baseline = read(i, unknowns).unwrap_or_else(|| panic!("{what}: the unknowns cannot be read"));
    let mut out = Vec::new();
    for known in knowns {
        let Some((old, now)) = current(i, known) else { continue };
        let Some(new) = alternative(known).or_else(|| default_alternative(&now)) else { continue };
        if i.set_value(known.value_reference, &new) != fmi2Status::fmi2OK {
            i.h.host.take(); // a refused value (an open end, a rule across parameters)
            continue;
        }
        let values = read(i, unknowns);
        i.h.host.take();
        let mut changed = Vec::new();
        for (k, ((unknown, _), (before, after))) in
            unknowns.iter().zip(baseline.iter().zip(values.iter().flatten())).enumerate()
        {
            if before != after {
                assert!(
                    unknown.may_depend_on(&known.name),
                    "{what}: {} changed when {} was set to {new:?}, but ModelStructure says it does not depend on it (unknown {k})",
                    unknown.name,
                    known.name
                );
                changed.push(unknown.name.clone());
            }
        }
        assert_eq!(i.set_value(known.value_reference, &old), fmi2Status::fmi2OK, "{what}: setting {} back", known.name);
        assert_eq!(read(i, unknowns).as_ref(), Some(&baseline), "{what}: {} set back, values differ", known.name);
        // a value the model refuses to compute with (parameters that do not fit together)
        // tested nothing: only knowns whose perturbed unknowns were read count
        if values.is_some() {
            out.push((known.name.clone(), changed));
        }
    }
    out
}

/// The knowns [`check_declared_dependencies`] perturbs, as the XML `xml` declares them:
/// (in Initialization Mode, at a communication point).
pub fn knowns(xml: &str) -> (Vec<Declared>, Vec<Declared>) {
    let variables = declared_variables(xml);
    // FMI 2.0 section 2.2.8: the knowns of Initialization Mode are the inputs and the
    // variables with initial="exact"; at a communication point, the inputs (a tunable
    // parameter set there must not change an output either: it acts from the next step)
    let initial = variables
        .iter()
        .filter(|v| v.causality == "input" || (v.initial.as_deref() == Some("exact") && v.causality != "output"))
        .cloned()
        .collect();
    let step = variables
        .iter()
        .filter(|v| v.causality == "input" || (v.causality == "parameter" && v.variability == "tunable"))
        .cloned()
        .collect();
    (initial, step)
}

/// Checks the FMU's declared dependencies by perturbation, in Initialization Mode (after
/// `script.parameters`) and at the communication point after `at` steps of `script`. Each
/// known is set to `alternative(known)`, or when that is None to [`default_alternative`] of
/// its current value, and then back to its current value.
pub fn check_declared_dependencies(
    h: &Harness,
    script: &Script,
    at: usize,
    alternative: &dyn Fn(&Declared) -> Option<Value>,
) -> Observed {
    let xml = model_description::model_description_xml(h.info());
    let variables = declared_variables(&xml);
    let structure = declared_model_structure(&xml);
    let with_declaration = |list: &[DeclaredUnknown]| -> Vec<(DeclaredUnknown, Declared)> {
        list.iter()
            .map(|u| (u.clone(), variables.iter().find(|v| v.name == u.name).expect("a declared variable").clone()))
            .collect()
    };
    let initial_unknowns = with_declaration(&structure.initial_unknowns);
    let outputs = with_declaration(&structure.outputs);
    let initial_refs: Vec<(&DeclaredUnknown, &Declared)> = initial_unknowns.iter().map(|(u, v)| (u, v)).collect();
    let output_refs: Vec<(&DeclaredUnknown, &Declared)> = outputs.iter().map(|(u, v)| (u, v)).collect();

    let (init_knowns, step_knowns) = knowns(&xml);
    let (init_knowns, step_knowns): (Vec<&Declared>, Vec<&Declared>) =
        (init_knowns.iter().collect(), step_knowns.iter().collect());

    let i = h.instantiate("dependencies-initial");
    for (vr, value) in &script.parameters {
        assert_eq!(i.set_value(*vr, value), fmi2Status::fmi2OK, "{:?}", h.host.take());
    }
    assert_eq!(i.setup(script.start, None), fmi2Status::fmi2OK);
    assert_eq!(i.enter(), fmi2Status::fmi2OK);
    let initial = perturb(&i, "Initialization Mode", &init_knowns, &initial_refs, alternative);
    i.free();

    let s = h.instantiate("dependencies-step");
    s.init(script.start, &script.parameters);
    s.continue_run(script, 0, at);
    let what = format!("at the communication point after {at} steps");
    let step = perturb(&s, &what, &step_knowns, &output_refs, alternative);
    s.free();
    h.host.take();
    Observed { initial, step }
}
