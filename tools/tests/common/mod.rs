//! Checks more than one of the tools' test files make.

use pneumatic_robot::declaration::variables::Causality;
use pneumatic_robot::models::all_declarations;

/// Asserts that every key of the FMU start values `json` (as `cargo xtask identify` and
/// `cargo xtask calibrate` write them) is a parameter of the closed-loop FMU, and every value a
/// finite number.
pub fn assert_parameters_of_the_closed_loop(json: &serde_json::Value) {
    let closed_loop = all_declarations()
        .into_iter()
        .find(|d| d.info.model_identifier == "PneumaticRobot")
        .unwrap();
    for (name, value) in json.as_object().unwrap() {
        let v = closed_loop
            .by_name(name)
            .unwrap_or_else(|| panic!("{name} is not a variable of the closed loop"));
        assert_eq!(v.causality, Causality::Parameter, "{name}");
        assert!(value.as_f64().is_some_and(f64::is_finite), "{name} = {value}");
    }
}
