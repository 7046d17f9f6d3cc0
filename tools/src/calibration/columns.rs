//! Which column of a lab's log holds which quantity of the recording, in which unit:
//! `--column dX10_meas=pot_x:mm --column p_meas[1]=P1:bar_gauge --time t:ms`. Without a
//! mapping the recording's columns carry the FMU's names in SI units.

/// A unit a log may use, as a factor (and, for gauge pressures, the atmosphere added) to the
/// recording's SI unit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unit {
    pub name: &'static str,
    pub factor: f64,
    /// A gauge pressure: the atmosphere is added after the factor.
    pub gauge: bool,
}

const fn unit(name: &'static str, factor: f64, gauge: bool) -> Unit {
    Unit { name, factor, gauge }
}

const TIME_UNITS: &[Unit] = &[unit("s", 1.0, false), unit("ms", 1e-3, false)];
const LENGTH_UNITS: &[Unit] = &[unit("m", 1.0, false), unit("cm", 1e-2, false), unit("mm", 1e-3, false)];
const ANGLE_UNITS: &[Unit] = &[
    unit("rad", 1.0, false),
    unit("deg", std::f64::consts::PI / 180.0, false),
];
const PRESSURE_UNITS: &[Unit] = &[
    unit("Pa", 1.0, false),
    unit("kPa", 1e3, false),
    unit("bar", 1e5, false),
    unit("Pa_gauge", 1.0, true),
    unit("kPa_gauge", 1e3, true),
    unit("bar_gauge", 1e5, true),
];
const FLOW_UNITS: &[Unit] = &[unit("kg/s", 1.0, false), unit("g/s", 1e-3, false)];

/// The recording's quantities: name, SI unit, and the units a log may give them in.
pub const QUANTITIES: &[(&str, &[Unit])] = &[
    ("time", TIME_UNITS),
    ("dX10_meas", LENGTH_UNITS),
    ("dX11_meas", LENGTH_UNITS),
    ("phi[1]", ANGLE_UNITS),
    ("phi[2]", ANGLE_UNITS),
    ("p_meas[1]", PRESSURE_UNITS),
    ("p_meas[2]", PRESSURE_UNITS),
    ("p_meas[3]", PRESSURE_UNITS),
    ("mdot[1]", FLOW_UNITS),
    ("mdot[2]", FLOW_UNITS),
    ("mdot[3]", FLOW_UNITS),
];

fn units_of(quantity: &str) -> Option<&'static [Unit]> {
    QUANTITIES.iter().find(|(q, _)| *q == quantity).map(|(_, u)| *u)
}

/// One column of the log: the recording's quantity, the log's column, its unit.
#[derive(Clone, Debug, PartialEq)]
pub struct Mapping {
    pub quantity: &'static str,
    pub column: String,
    pub unit: Unit,
}

/// The mapping of a log's columns (empty: the FMU's names in SI units).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ColumnMap {
    pub mappings: Vec<Mapping>,
    /// Every pressure column is gauge (`--gauge`).
    pub gauge: bool,
}

fn parse_unit(quantity: &'static str, text: &str, argument: &str) -> Result<Unit, String> {
    let units = units_of(quantity).unwrap_or(&[]);
    units.iter().copied().find(|u| u.name == text).ok_or_else(|| {
        format!(
            "{argument}: \"{text}\" is not a unit of {quantity}; allowed: {}",
            units.iter().map(|u| u.name).collect::<Vec<_>>().join(", ")
        )
    })
}

impl ColumnMap {
    /// Adds `--column QUANTITY=COLUMN[:UNIT]` (the SI unit when none is given).
    pub fn add_column(&mut self, argument: &str) -> Result<(), String> {
        let shown = format!("--column {argument}");
        let (quantity, rest) = argument.split_once('=').ok_or_else(|| {
            format!("{shown}: expected QUANTITY=COLUMN[:UNIT], e.g. dX10_meas=pot_x:mm or p_meas[1]=P1:bar")
        })?;
        let quantity = QUANTITIES
            .iter()
            .map(|(q, _)| *q)
            .find(|q| *q == quantity.trim() && *q != "time")
            .ok_or_else(|| {
                format!(
                    "{shown}: \"{}\" is not a quantity of the recording; allowed: {} (the time column: --time COLUMN[:UNIT])",
                    quantity.trim(),
                    QUANTITIES.iter().skip(1).map(|(q, _)| *q).collect::<Vec<_>>().join(", ")
                )
            })?;
        self.add(quantity, rest, &shown)
    }

    /// Adds `--time COLUMN[:UNIT]`.
    pub fn add_time(&mut self, argument: &str) -> Result<(), String> {
        self.add("time", argument, &format!("--time {argument}"))
    }

    fn add(&mut self, quantity: &'static str, rest: &str, shown: &str) -> Result<(), String> {
        // The unit follows the last colon (a column name with colons needs its unit given).
        let (column, unit) = match rest.rsplit_once(':') {
            Some((column, unit)) => (column.trim(), parse_unit(quantity, unit.trim(), shown)?),
            None => (rest.trim(), units_of(quantity).map_or(unit("", 1.0, false), |u| u[0])),
        };
        if column.is_empty() {
            return Err(format!("{shown}: no column name"));
        }
        if self.mappings.iter().any(|m| m.quantity == quantity) {
            return Err(format!("{shown}: {quantity} is mapped twice"));
        }
        self.mappings.push(Mapping {
            quantity,
            column: column.to_string(),
            unit,
        });
        Ok(())
    }

    pub fn get(&self, quantity: &str) -> Option<&Mapping> {
        self.mappings.iter().find(|m| m.quantity == quantity)
    }

    /// The factor and offset from the log's values of `quantity` to SI: `si = factor·v + offset`.
    pub fn conversion(&self, quantity: &str, atmosphere: f64) -> (f64, f64) {
        let unit = self.get(quantity).map(|m| m.unit);
        let factor = unit.map_or(1.0, |u| u.factor);
        let is_pressure = quantity.starts_with("p_meas");
        let gauge = unit.is_some_and(|u| u.gauge) || (self.gauge && is_pressure);
        (factor, if gauge { atmosphere } else { 0.0 })
    }

    /// The unit's name of `quantity` as the log gives it (with "gauge" for `--gauge`).
    pub fn unit_name(&self, quantity: &str) -> String {
        let si = units_of(quantity).map_or("", |u| u[0].name);
        let name = self.get(quantity).map_or(si, |m| m.unit.name);
        if self.gauge && quantity.starts_with("p_meas") && !name.ends_with("_gauge") {
            format!("{name} (gauge, --gauge)")
        } else {
            name.to_string()
        }
    }
}
