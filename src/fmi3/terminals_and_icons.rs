//! FMI 3.0 `terminalsAndIcons/terminalsAndIcons.xml`, generated from the variable declaration
//! seen as FMI 3 arrays ([`super::variables::Fmi3View`]), next to the model description
//! (`cargo xtask fmu` packs it with the icon drawn from the model).
//!
//! Two terminals join the plant and the controller: `valveCommands` (the array `mdot`, the
//! controller's output and the plant's input) and `sensorSignals` (`dX10_meas`, `dX11_meas`,
//! `p_meas`, the plant's outputs and the controller's inputs). A tool that matches terminals then makes two
//! connections instead of eight scalar ones (3 mass flows, 2 potentiometers, 3 pressures).

use super::variables::Fmi3View;
use crate::declaration::variables::{Causality, ModelDeclaration};
use crate::fmi::xml::xml_escape;
use std::fmt::Write;

/// One terminal: name, kind (the same on both sides, so a tool knows they fit), description,
/// and its members' FMI 3 variable names (member name = variable name, so a `plug` matches
/// them by name).
pub struct TerminalSpec {
    pub name: &'static str,
    pub kind: &'static str,
    pub description: &'static str,
    pub members: &'static [&'static str],
}

pub const TERMINALS: &[TerminalSpec] = &[
    TerminalSpec {
        name: "valveCommands",
        kind: "PneumaticRobot.ValveCommands",
        description: "Mass-flow commands of the three muscle valves, kg/s (controller to plant)",
        members: &["mdot"],
    },
    TerminalSpec {
        name: "sensorSignals",
        kind: "PneumaticRobot.SensorSignals",
        description: "Measured potentiometer length changes and muscle pressures (plant to controller)",
        members: &["dX10_meas", "dX11_meas", "p_meas"],
    },
];

/// The terminals `decl` carries. An FMU carries them when it is one side of the
/// plant–controller connection: every terminal's members are all its inputs or all its
/// outputs, and at least one terminal is an input. The closed loop has both sides inside and
/// shows every member as an output: it carries none.
pub fn terminals_of(decl: &ModelDeclaration) -> Vec<&'static TerminalSpec> {
    let fmi3 = Fmi3View::new(decl);
    let direction = |t: &TerminalSpec| -> Option<Causality> {
        let causalities: Vec<Causality> = t
            .members
            .iter()
            .map(|m| fmi3.by_name(m).map(|a| a.causality))
            .collect::<Option<_>>()?;
        let first = causalities[0];
        (matches!(first, Causality::Input | Causality::Output) && causalities.iter().all(|&c| c == first))
            .then_some(first)
    };
    let directions: Option<Vec<Causality>> = TERMINALS.iter().map(direction).collect();
    match directions {
        Some(d) if d.contains(&Causality::Input) => TERMINALS.iter().collect(),
        _ => Vec::new(),
    }
}

/// The icon's extent in the diagram coordinates (-100..100 both ways).
const EXTENT: f64 = 100.0;

/// `terminalsAndIcons.xml` of `decl`: the icon's placement and its terminals (without
/// terminal graphics of their own: the optional `TerminalGraphicalRepresentation` would
/// need an icon file per terminal).
pub fn terminals_and_icons_xml(decl: &ModelDeclaration) -> String {
    let mut out =
        String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiTerminalsAndIcons fmiVersion=\"3.0\">\n");
    let _ = writeln!(
        out,
        "  <GraphicalRepresentation>\n    <CoordinateSystem x1=\"-{EXTENT}\" y1=\"-{EXTENT}\" x2=\"{EXTENT}\" y2=\"{EXTENT}\" suggestedScalingFactorTo_mm=\"0.1\"/>\n    <Icon x1=\"-{EXTENT}\" y1=\"-{EXTENT}\" x2=\"{EXTENT}\" y2=\"{EXTENT}\"/>\n  </GraphicalRepresentation>"
    );
    let terminals = terminals_of(decl);
    if !terminals.is_empty() {
        out.push_str("  <Terminals>\n");
        for t in &terminals {
            let _ = writeln!(
                out,
                "    <Terminal name=\"{}\" matchingRule=\"plug\" terminalKind=\"{}\" description=\"{}\">",
                t.name,
                t.kind,
                xml_escape(t.description)
            );
            for m in t.members {
                let _ = writeln!(
                    out,
                    "      <TerminalMemberVariable variableName=\"{m}\" memberName=\"{m}\" variableKind=\"signal\"/>"
                );
            }
            out.push_str("    </Terminal>\n");
        }
        out.push_str("  </Terminals>\n");
    }
    out.push_str("</fmiTerminalsAndIcons>\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi3::variables::view;
    use crate::models::all_declarations;

    fn find(id: &str) -> &'static ModelDeclaration {
        all_declarations()
            .into_iter()
            .find(|d| d.info.model_identifier == id)
            .unwrap()
    }

    /// The plant's and the controller's terminals fit: same names, kinds and members, each
    /// member an output on one side and an input on the other, and together they carry the
    /// eight scalar signals that join the two FMUs.
    #[test]
    fn plant_and_controller_terminals_connect_in_two_instead_of_eight() {
        let plant = find("PneumaticRobotPlant");
        let controller = find("PneumaticRobotController");
        let (tp, tc) = (terminals_of(plant), terminals_of(controller));
        assert_eq!(tp.len(), 2);
        assert_eq!(
            tp.iter().map(|t| t.name).collect::<Vec<_>>(),
            tc.iter().map(|t| t.name).collect::<Vec<_>>()
        );
        let mut scalars = 0;
        for t in &tp {
            for m in t.members {
                let (a, b) = (view(plant).by_name(m).unwrap(), view(controller).by_name(m).unwrap());
                assert_ne!(a.causality, b.causality, "{m}");
                assert!(matches!(
                    (a.causality, b.causality),
                    (Causality::Input, Causality::Output) | (Causality::Output, Causality::Input)
                ));
                assert_eq!(a.len(), b.len(), "{m}");
                scalars += a.len();
            }
        }
        // mdot[1..3], dX10_meas, dX11_meas, p_meas[1..3].
        assert_eq!(scalars, 8);
        // The closed loop has plant and controller inside: no terminal to connect.
        assert!(terminals_of(find("PneumaticRobot")).is_empty());
        let xml = terminals_and_icons_xml(plant);
        assert_eq!(xml.matches("<TerminalMemberVariable").count(), 4);
        assert!(xml.contains("variableName=\"p_meas\""));
    }
}
