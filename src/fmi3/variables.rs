//! The FMI 3.0 view of a variable declaration (docs/model.md §10): the elements `name[1]`, `name[2]`, …
//! of a vector declared in one go become one FMI 3 array variable `name` with a
//! `<Dimension start="N"/>`, the state derivatives `der(x[1])`, `der(x[2])`, … become `der(x)`,
//! and everything else stays scalar.
//!
//! The declaration (`crate::declaration::variables`) stays the one list of variables; FMI 2.0 sees
//! it element by element, FMI 3.0 through this view. An FMI 3 value reference is the index of
//! the variable in the view (as an FMI 2 value reference is the index in the declaration), and
//! the view maps every declaration scalar to its FMI 3 variable and element index.

use crate::declaration::variables::{Causality, ModelDeclaration, ValueReference, VarType, Variability, Variable};
use std::collections::HashMap;
use std::sync::OnceLock;

/// One FMI 3.0 variable: a scalar, or an array of declaration scalars.
#[derive(Clone, Debug, PartialEq)]
pub struct ArrayVariable {
    pub name: String,
    /// The FMI 3 value reference (the index in [`Fmi3View::variables`]).
    pub value_reference: u32,
    /// The declaration's (FMI 2) value references of the elements, in row-major order (one
    /// for a scalar).
    pub elements: Vec<u32>,
    /// The array's `<Dimension start>`; `None` for a scalar.
    pub dimension: Option<usize>,
    pub var_type: VarType,
    pub causality: Causality,
    pub variability: Variability,
}

impl ArrayVariable {
    /// Number of scalar elements (1 for a scalar).
    pub fn len(&self) -> usize {
        self.elements.len()
    }

    /// Always false: a variable has at least one element.
    pub fn is_empty(&self) -> bool {
        self.elements.is_empty()
    }

    /// The declaration scalar of the first element (the one carrying unit, initial, …, which all
    /// elements share).
    pub fn first<'a>(&self, decl: &'a ModelDeclaration) -> &'a Variable {
        &decl.variables[self.elements[0] as usize]
    }
}

/// The FMI 3.0 variables of one model.
#[derive(Clone, Debug, PartialEq)]
pub struct Fmi3View {
    pub variables: Vec<ArrayVariable>,
    /// Declaration value reference -> (FMI 3 value reference, element index).
    scalar: Vec<(u32, usize)>,
}

/// `("x", k)` for a name `x[k]` (k ≥ 1), `("der(x)", k)` for `der(x[k])`.
fn split_element(name: &str) -> Option<(String, usize)> {
    let (inner, wrap) = match name.strip_prefix("der(").and_then(|n| n.strip_suffix(')')) {
        Some(inner) => (inner, true),
        None => (name, false),
    };
    let (base, index) = inner.strip_suffix(']')?.rsplit_once('[')?;
    let index: usize = index.parse().ok().filter(|&k| k >= 1)?;
    if base.is_empty() || base.ends_with(']') {
        return None;
    }
    Some((if wrap { format!("der({base})") } else { base.into() }, index))
}

/// Whether two elements may share one FMI 3 array variable: everything FMI 3 states once per
/// array (type, causality, variability, initial, unit, display unit, nominal, min, max) is the
/// same, and either both or neither have a start value and are state derivatives.
fn same_array_attributes(a: &Variable, b: &Variable) -> bool {
    a.var_type == b.var_type
        && a.causality == b.causality
        && a.variability == b.variability
        && a.initial == b.initial
        && a.unit == b.unit
        && a.display_unit == b.display_unit
        && a.nominal == b.nominal
        && a.min == b.min
        && a.max == b.max
        && a.start.is_some() == b.start.is_some()
        && a.derivative_of.is_some() == b.derivative_of.is_some()
}

/// Replaces `{i}` in an array description template by the index name `i` (`phi{i}` becomes
/// `phi_i`, `muscle {i}` becomes `muscle i`) and says the range.
pub fn array_description(template: &str, n: usize) -> String {
    let mut out = String::with_capacity(template.len() + 16);
    let mut rest = template;
    while let Some(k) = rest.find("{i}") {
        let before = &rest[..k];
        out.push_str(before);
        if before.chars().last().is_some_and(|c| c.is_alphanumeric()) {
            out.push('_');
        }
        out.push('i');
        rest = &rest[k + 3..];
    }
    out.push_str(rest);
    if template.contains("{i}") {
        out.push_str(&format!(" (i = 1..{n})"));
    }
    out
}

/// The template with `{i}` that gives each of `descriptions` (of elements 1, 2, …) for its
/// index: a standalone `1` of the first description that is the index in all of them.
fn inferred_template(descriptions: &[&str]) -> Option<String> {
    if descriptions.len() < 2 {
        return None;
    }
    let first = descriptions[0];
    let bytes = first.as_bytes();
    first.match_indices('1').find_map(|(k, _)| {
        let digit_before = k > 0 && bytes[k - 1].is_ascii_digit();
        let digit_after = bytes.get(k + 1).is_some_and(u8::is_ascii_digit);
        if digit_before || digit_after {
            return None;
        }
        let template = format!("{}{{i}}{}", &first[..k], &first[k + 1..]);
        descriptions
            .iter()
            .enumerate()
            .all(|(i, d)| template.replace("{i}", &(i + 1).to_string()) == *d)
            .then_some(template)
    })
}

impl Fmi3View {
    /// Builds the view of `decl` (cheap; [`view`] keeps one per exported model).
    ///
    /// Panics if the declaration's state derivatives do not follow its state arrays element by
    /// element (a `der(x)` array must be the derivative of one array `x`, in the same order):
    /// a declaration bug that the unit tests would catch for every exported model.
    pub fn new(decl: &ModelDeclaration) -> Self {
        let vars = &decl.variables;
        let mut variables: Vec<ArrayVariable> = Vec::new();
        let mut k = 0;
        while k < vars.len() {
            // The run x[1], x[2], … of consecutive value references; an array only if every
            // element has the attributes of the first, else its elements stay scalars.
            let mut run = 1;
            if let Some((base, 1)) = split_element(&vars[k].name) {
                while k + run < vars.len()
                    && split_element(&vars[k + run].name) == Some((base.clone(), run + 1))
                    && vars[k + run].value_reference == vars[k].value_reference + run as u32
                {
                    run += 1;
                }
                if vars[k + 1..k + run].iter().all(|v| same_array_attributes(&vars[k], v)) {
                    variables.push(ArrayVariable {
                        name: base,
                        value_reference: variables.len() as u32,
                        elements: vars[k..k + run].iter().map(|v| v.value_reference).collect(),
                        dimension: Some(run),
                        var_type: vars[k].var_type,
                        causality: vars[k].causality,
                        variability: vars[k].variability,
                    });
                    k += run;
                    continue;
                }
            }
            for v in &vars[k..k + run] {
                variables.push(ArrayVariable {
                    name: v.name.clone(),
                    value_reference: variables.len() as u32,
                    elements: vec![v.value_reference],
                    dimension: None,
                    var_type: v.var_type,
                    causality: v.causality,
                    variability: v.variability,
                });
            }
            k += run;
        }
        let mut scalar = vec![(u32::MAX, 0); vars.len()];
        for a in &variables {
            for (index, &vr) in a.elements.iter().enumerate() {
                scalar[vr as usize] = (a.value_reference, index);
            }
        }
        let view = Self { variables, scalar };
        for a in &view.variables {
            let states: Vec<Option<ValueReference>> =
                a.elements.iter().map(|&vr| vars[vr as usize].derivative_of).collect();
            let Some(Some(first)) = states.first().copied() else {
                continue;
            };
            let state = view.variable(view.of_scalar(first).0).expect("state in the view");
            assert!(
                states
                    .iter()
                    .map(|s| s.expect("all elements are derivatives"))
                    .eq(state.elements.iter().copied()),
                "{}: the derivatives of a state array must form one array in the same order (state {})",
                a.name,
                state.name
            );
        }
        view
    }

    /// The FMI 3 variable with value reference `vr`.
    pub fn variable(&self, vr: u32) -> Option<&ArrayVariable> {
        self.variables.get(vr as usize)
    }

    /// The FMI 3 variable holding declaration scalar `scalar_vr`, and the element index.
    ///
    /// Panics if `scalar_vr` is not a value reference of the declaration.
    pub fn of_scalar(&self, scalar_vr: u32) -> (u32, usize) {
        self.scalar[scalar_vr as usize]
    }

    /// The FMI 3 variable called `name`.
    pub fn by_name(&self, name: &str) -> Option<&ArrayVariable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// The FMI 3 value references of the declaration scalars `scalars`, each once, in the order
    /// of their first appearance (for an array's dependencies: the union over its elements).
    pub fn arrays_of(&self, scalars: impl IntoIterator<Item = ValueReference>) -> Vec<u32> {
        let mut out: Vec<u32> = Vec::new();
        for vr in scalars {
            let a = self.of_scalar(vr).0;
            if !out.contains(&a) {
                out.push(a);
            }
        }
        out
    }

    /// FMI 3 `dependencies` of `a`: the union over its elements of the declared dependencies, as
    /// FMI 3 value references in ascending order.
    pub fn dependencies(&self, decl: &ModelDeclaration, a: &ArrayVariable) -> Vec<u32> {
        let mut deps = self.arrays_of(
            a.elements
                .iter()
                .flat_map(|&vr| decl.variables[vr as usize].dependencies.iter().copied()),
        );
        deps.sort_unstable();
        deps
    }

    /// The FMI 3 variable `a` is the derivative of (`Float64/@derivative`), if it is one.
    pub fn derivative_of(&self, decl: &ModelDeclaration, a: &ArrayVariable) -> Option<u32> {
        a.first(decl).derivative_of.map(|state| self.of_scalar(state).0)
    }

    /// The description of `a`: the declaration's for a scalar; for an array, the vector's
    /// template (`Variable::array_description`) with the index named. For an array declared
    /// element by element (parameters), the template its element descriptions follow (a `1` in
    /// the first that is the index in every element), else their one common description, else
    /// the element descriptions one after the other (`[1] …; [2] …`: the first alone would
    /// misdescribe the others).
    pub fn description(&self, decl: &ModelDeclaration, a: &ArrayVariable) -> String {
        let first = a.first(decl);
        let Some(n) = a.dimension else {
            return first.description.clone();
        };
        if let Some(template) = &first.array_description {
            return array_description(template, n);
        }
        let descriptions: Vec<&str> = a
            .elements
            .iter()
            .map(|&vr| decl.variables[vr as usize].description.as_str())
            .collect();
        if let Some(template) = inferred_template(&descriptions) {
            return array_description(&template, n);
        }
        if descriptions.iter().all(|d| *d == descriptions[0]) {
            return first.description.clone();
        }
        descriptions
            .iter()
            .enumerate()
            .map(|(k, d)| format!("[{}] {d}", k + 1))
            .collect::<Vec<_>>()
            .join("; ")
    }

    /// The continuous-state derivative variables in the order of the ME state vector
    /// (`ModelStructure/ContinuousStateDerivative`).
    pub fn state_derivatives(&self, decl: &ModelDeclaration) -> Vec<u32> {
        self.arrays_of(decl.states.iter().map(|s| s.derivative))
    }

    /// The event-indicator variables in the order of the indicator vector
    /// (`ModelStructure/EventIndicator`).
    pub fn event_indicators(&self, decl: &ModelDeclaration) -> Vec<u32> {
        self.arrays_of(decl.event_indicator_variables.iter().copied())
    }
}

/// The FMI 3 view of an exported model (one of `models::all_declarations()`), built once.
///
/// Panics for a declaration that is not one of the exported models (build [`Fmi3View::new`]
/// for others).
pub fn view(decl: &'static ModelDeclaration) -> &'static Fmi3View {
    type Views = HashMap<&'static str, (&'static ModelDeclaration, Fmi3View)>;
    static VIEWS: OnceLock<Views> = OnceLock::new();
    let views = VIEWS.get_or_init(|| {
        crate::models::all_declarations()
            .into_iter()
            .map(|d| (d.info.model_identifier, (d, Fmi3View::new(d))))
            .collect()
    });
    match views.get(decl.info.model_identifier) {
        Some((d, v)) if std::ptr::eq(*d, decl) => v,
        _ => panic!(
            "{} is not an exported model declaration: use Fmi3View::new",
            decl.info.model_identifier
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::all_declarations;

    #[test]
    fn element_names_split_into_base_and_index() {
        assert_eq!(split_element("phi[2]"), Some(("phi".into(), 2)));
        assert_eq!(split_element("der(p[3])"), Some(("der(p)".into(), 3)));
        assert_eq!(
            split_element("ctrl.traj.wp.phi1[8]"),
            Some(("ctrl.traj.wp.phi1".into(), 8))
        );
        assert_eq!(split_element("phi"), None);
        assert_eq!(split_element("x[0]"), None);
        assert_eq!(split_element("[1]"), None);
        assert_eq!(split_element("der(time)"), None);
    }

    #[test]
    fn every_scalar_is_exactly_one_element_and_value_references_are_indices() {
        for decl in all_declarations() {
            let v = view(decl);
            let mut seen = vec![0; decl.variables.len()];
            for (k, a) in v.variables.iter().enumerate() {
                assert_eq!(a.value_reference as usize, k);
                assert_eq!(a.dimension.unwrap_or(1), a.elements.len());
                for (i, &vr) in a.elements.iter().enumerate() {
                    seen[vr as usize] += 1;
                    assert_eq!(v.of_scalar(vr), (a.value_reference, i));
                    let s = &decl.variables[vr as usize];
                    assert_eq!(
                        (s.var_type, s.causality, s.variability),
                        (a.var_type, a.causality, a.variability)
                    );
                    let expected = match a.dimension {
                        None => a.name.clone(),
                        Some(_) => match a.name.strip_prefix("der(").and_then(|n| n.strip_suffix(')')) {
                            Some(inner) => format!("der({inner}[{}])", i + 1),
                            None => format!("{}[{}]", a.name, i + 1),
                        },
                    };
                    assert_eq!(s.name, expected);
                }
            }
            assert!(seen.iter().all(|&n| n == 1), "{}", decl.info.model_identifier);
            let mut names: Vec<&str> = v.variables.iter().map(|a| a.name.as_str()).collect();
            names.sort_unstable();
            names.dedup();
            assert_eq!(names.len(), v.variables.len(), "unique FMI 3 names");
        }
    }

    #[test]
    fn the_plant_has_its_vectors_as_arrays() {
        let decl = crate::models::all_declarations()
            .into_iter()
            .find(|d| d.info.model_identifier == "PneumaticRobotPlant")
            .unwrap();
        let v = view(decl);
        let dim = |name: &str| v.by_name(name).unwrap_or_else(|| panic!("{name}")).dimension;
        assert_eq!(dim("time"), None);
        assert_eq!(dim("phi"), Some(2));
        assert_eq!(dim("omega"), Some(2));
        assert_eq!(dim("p"), Some(3));
        assert_eq!(dim("mdot"), Some(3));
        assert_eq!(dim("der(phi)"), Some(2));
        assert_eq!(dim("der(p)"), Some(3));
        assert_eq!(dim("eventIndicator"), Some(14));
        assert_eq!(dim("plant.phi_start"), Some(2));
        assert_eq!(dim("dX10"), None);
        let phi = v.by_name("phi").unwrap();
        let der_phi = v.by_name("der(phi)").unwrap();
        assert_eq!(v.derivative_of(decl, der_phi), Some(phi.value_reference));
        assert_eq!(v.derivative_of(decl, phi), None);
        let ders: Vec<&str> = v
            .state_derivatives(decl)
            .iter()
            .map(|&d| v.variables[d as usize].name.as_str())
            .collect();
        assert_eq!(ders, ["der(phi)", "der(omega)", "der(p)"]);
        assert_eq!(
            v.event_indicators(decl),
            [v.by_name("eventIndicator").unwrap().value_reference]
        );
        assert_eq!(
            v.description(decl, phi),
            "Joint angle phi_i of the top plate (true plant state) (i = 1..2)"
        );
        assert_eq!(
            v.description(decl, v.by_name("mdot").unwrap()),
            "Commanded mass flow into muscle i (positive: filling); limited by the valve and supply, see mdot_eff (i = 1..3)"
        );
        assert!(v
            .description(decl, der_phi)
            .starts_with("Time derivative of phi[i]: Joint angle phi_i"));
        // dependencies of an array: the union over its elements, as FMI 3 references
        let deps = v.dependencies(decl, v.by_name("F").unwrap());
        assert_eq!(deps, [phi.value_reference, v.by_name("p").unwrap().value_reference]);
    }

    #[test]
    fn elements_that_differ_stay_scalars() {
        use crate::declaration::variables::{DeclarationBuilder, ModelInfo};
        let mut b = DeclarationBuilder::new(&crate::models::units::UNITS);
        b.time();
        b.real_parameter("a[1]", 1.0, "m", "first", false);
        b.real_parameter("a[2]", 2.0, "s", "second", false);
        b.real_parameter("c[1]", 1.0, "m", "c one", true);
        b.real_parameter("c[2]", 2.0, "m", "c two", true);
        b.real_parameter("d[2]", 2.0, "m", "no first element", true);
        let decl = b.finish(ModelInfo {
            model_identifier: "T",
            model_name: "T",
            description: "",
            stop_time: 1.0,
            step_size: 1.0,
            tolerance: 1e-6,
            provides_directional_derivative: false,
        });
        let v = Fmi3View::new(&decl);
        let names: Vec<(&str, Option<usize>)> = v.variables.iter().map(|a| (a.name.as_str(), a.dimension)).collect();
        assert_eq!(
            names,
            [
                ("time", None),
                ("a[1]", None),
                ("a[2]", None),
                ("c", Some(2)),
                ("d[2]", None)
            ]
        );
        assert_eq!(v.description(&decl, &v.variables[3]), "[1] c one; [2] c two");
    }

    #[test]
    fn descriptions_of_element_wise_arrays() {
        assert_eq!(
            inferred_template(&["Angular position of muscle 1 of 3", "Angular position of muscle 2 of 3"]).as_deref(),
            Some("Angular position of muscle {i} of 3")
        );
        assert_eq!(
            inferred_template(&["Waypoint 1: phi1", "Waypoint 2: phi1"]).as_deref(),
            Some("Waypoint {i}: phi1")
        );
        assert_eq!(inferred_template(&["x 11", "x 12"]), None);
        assert_eq!(inferred_template(&["phi1 about x", "phi2 about y"]), None);
        let decl = all_declarations()[0];
        let v = view(decl);
        let description = |name: &str| v.description(decl, v.by_name(name).unwrap());
        assert_eq!(
            description("plant.gamma"),
            "Angular position of muscle i on the attachment circles (i = 1..3)"
        );
        assert_eq!(
            description("plant.phi_start"),
            "[1] Initial angle phi1 (rotation about the base x axis); [2] Initial angle phi2 (rotation about the rotated y axis)"
        );
    }
}
