//! Units as a model description declares them: a unit's base-unit exponents and its display
//! units (`UnitDefinitions`), and the table of units a family of models uses. The table itself
//! belongs to the models (the wrist's is `crate::models::units::UNITS`); a declaration carries
//! a reference to the table its variables' units come from.

/// A unit: its name, exponents of (kg, m, s, K, rad), and display units `(name, factor)`
/// with `display = factor · value`.
#[derive(Debug, PartialEq)]
pub struct UnitDef {
    pub name: &'static str,
    pub exponents: [i32; 5],
    pub display: &'static [(&'static str, f64)],
}

/// The units a family of models may use, and which of them a tool should show in their first
/// display unit by default (a variable's `displayUnit`).
#[derive(Debug, PartialEq)]
pub struct UnitTable {
    pub units: &'static [UnitDef],
    /// Units whose variables are shown in the unit's first display unit by default.
    pub shown_in_display_unit: &'static [&'static str],
}

impl UnitTable {
    /// The definition of the unit `name`, if the table has it.
    pub fn lookup(&self, name: &str) -> Option<&'static UnitDef> {
        self.units.iter().find(|u| u.name == name)
    }

    /// The display unit a variable of `unit` is shown in by default, if any.
    pub fn default_display_unit(&self, unit: &str) -> Option<&'static str> {
        if self.shown_in_display_unit.contains(&unit) {
            self.lookup(unit).and_then(|u| u.display.first()).map(|d| d.0)
        } else {
            None
        }
    }
}

/// Offset of a display unit (only degC has one).
pub fn display_offset(display: &str) -> f64 {
    if display == "degC" {
        -273.15
    } else {
        0.0
    }
}
