//! The wrist's units: every SI unit its declarations use, with base-unit exponents for
//! `UnitDefinitions` and the display units a tool may show (the machinery is
//! `crate::declaration::units`).

use crate::declaration::units::{UnitDef, UnitTable};

const DEG: f64 = 180.0 / std::f64::consts::PI;

/// Every unit a declaration of the wrist may use (a unit missing here is a programming error
/// caught by the model-description tests); angles, rates, pressures, flows and lengths are shown
/// in deg, deg/s, bar, g/s and mm by default.
pub static UNITS: UnitTable = UnitTable {
    units: UNIT_DEFINITIONS,
    shown_in_display_unit: &["rad", "rad/s", "Pa", "kg/s", "m"],
};

const UNIT_DEFINITIONS: &[UnitDef] = &[
    UnitDef {
        name: "Hz",
        exponents: [0, 0, -1, 0, 0],
        display: &[],
    },
    UnitDef {
        name: "rad2/s2",
        exponents: [0, 0, -2, 0, 2],
        display: &[],
    },
    UnitDef {
        name: "N2.m2",
        exponents: [2, 4, -4, 0, 0],
        display: &[],
    },
    UnitDef {
        name: "s",
        exponents: [0, 0, 1, 0, 0],
        display: &[("ms", 1e3)],
    },
    UnitDef {
        name: "1/s",
        exponents: [0, 0, -1, 0, 0],
        display: &[],
    },
    UnitDef {
        name: "m",
        exponents: [0, 1, 0, 0, 0],
        display: &[("mm", 1e3)],
    },
    UnitDef {
        name: "1/m",
        exponents: [0, -1, 0, 0, 0],
        display: &[],
    },
    UnitDef {
        name: "m2",
        exponents: [0, 2, 0, 0, 0],
        display: &[("mm2", 1e6)],
    },
    UnitDef {
        name: "m3",
        exponents: [0, 3, 0, 0, 0],
        display: &[("cm3", 1e6)],
    },
    UnitDef {
        name: "rad",
        exponents: [0, 0, 0, 0, 1],
        display: &[("deg", DEG)],
    },
    UnitDef {
        name: "rad/s",
        exponents: [0, 0, -1, 0, 1],
        display: &[("deg/s", DEG)],
    },
    UnitDef {
        name: "rad/s2",
        exponents: [0, 0, -2, 0, 1],
        display: &[("deg/s2", DEG)],
    },
    UnitDef {
        name: "Pa",
        exponents: [1, -1, -2, 0, 0],
        display: &[("bar", 1e-5)],
    },
    UnitDef {
        name: "Pa/s",
        exponents: [1, -1, -3, 0, 0],
        display: &[("bar/s", 1e-5)],
    },
    UnitDef {
        name: "1/Pa",
        exponents: [-1, 1, 2, 0, 0],
        display: &[],
    },
    UnitDef {
        name: "m/Pa",
        exponents: [-1, 2, 2, 0, 0],
        display: &[],
    },
    UnitDef {
        name: "m2/Pa",
        exponents: [-1, 3, 2, 0, 0],
        display: &[],
    },
    UnitDef {
        name: "m3/Pa",
        exponents: [-1, 4, 2, 0, 0],
        display: &[],
    },
    UnitDef {
        name: "kg/s",
        exponents: [1, 0, -1, 0, 0],
        display: &[("g/s", 1e3)],
    },
    UnitDef {
        name: "kg",
        exponents: [1, 0, 0, 0, 0],
        display: &[("g", 1e3)],
    },
    UnitDef {
        name: "kg/m3",
        exponents: [1, -3, 0, 0, 0],
        display: &[],
    },
    UnitDef {
        name: "kg.m2",
        exponents: [1, 2, 0, 0, 0],
        display: &[],
    },
    UnitDef {
        name: "m/s2",
        exponents: [0, 1, -2, 0, 0],
        display: &[],
    },
    UnitDef {
        name: "N",
        exponents: [1, 1, -2, 0, 0],
        display: &[],
    },
    UnitDef {
        name: "N/m",
        exponents: [1, 0, -2, 0, 0],
        display: &[],
    },
    UnitDef {
        name: "N/m2",
        exponents: [1, -1, -2, 0, 0],
        display: &[],
    },
    UnitDef {
        name: "N/m3",
        exponents: [1, -2, -2, 0, 0],
        display: &[],
    },
    UnitDef {
        name: "N/s",
        exponents: [1, 1, -3, 0, 0],
        display: &[],
    },
    UnitDef {
        name: "N.m",
        exponents: [1, 2, -2, 0, 0],
        display: &[],
    },
    UnitDef {
        name: "N.m/rad",
        exponents: [1, 2, -2, 0, -1],
        display: &[],
    },
    UnitDef {
        name: "N.m.s/rad",
        exponents: [1, 2, -1, 0, -1],
        display: &[],
    },
    UnitDef {
        name: "K",
        exponents: [0, 0, 0, 1, 0],
        display: &[("degC", 1.0)],
    },
    UnitDef {
        name: "J/(kg.K)",
        exponents: [0, 2, -2, -1, 0],
        display: &[],
    },
    UnitDef {
        name: "m3/(s.Pa)",
        exponents: [-1, 4, 1, 0, 0],
        display: &[],
    },
    UnitDef {
        name: "rad2",
        exponents: [0, 0, 0, 0, 2],
        display: &[],
    },
    UnitDef {
        name: "rad2/s",
        exponents: [0, 0, -1, 0, 2],
        display: &[],
    },
    UnitDef {
        name: "rad2/s3",
        exponents: [0, 0, -3, 0, 2],
        display: &[],
    },
    UnitDef {
        name: "N2.m2/s",
        exponents: [2, 4, -5, 0, 0],
        display: &[],
    },
];
