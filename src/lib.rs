//! FMI 2.0 and 3.0 FMUs (Co-Simulation and Model Exchange) of a pneumatic-muscle robot wrist:
//! the plant, the paper's flatness-based controller with its Kalman friction observer, and the
//! closed loop, all from this one library.
//!
//! The crate is layered like the FMI reference FMUs, and data flows one way:
//!
//! * [`fmi2`], [`fmi3`] — the two thin C boundaries: each standard's types, its table of
//!   allowed states per function, the exported functions and its model description. Neither
//!   imports the other.
//! * [`fmi`] — the FMI core both boundaries call: the instance over a model, the call-sequence
//!   states, initialisation, setting rules, stepping, Model Exchange, FMU states, the model
//!   registry, logging, the guarded C-boundary helpers and the XML helpers. It knows variables
//!   only by value reference and models only through [`fmi::FmuModel`]; the list of models
//!   reaches it from the crate root ([`exported_models`]), so it imports nothing of [`models`].
//! * [`models`] — one thin description per FMU (its variable declaration and the step that
//!   wires physics and control to those variables).
//! * [`declaration`] — the vocabulary below both the core and the models: causality,
//!   variability, types, the declaration builder, the value store and the unit machinery.
//!   It imports nothing of the crate.
//! * [`ssp`] — the SSP of the plant and controller, written from their declarations.
//! * [`simulation`] — the plant integrated between communication points or samples, and the
//!   sampled closed loop. No FMI.
//! * [`physics`], [`control`] and [`numerics`] — kinematics, muscle, pneumatics, rigid-body
//!   dynamics, sensors; the controller and observer; the integrators. Pure Rust, no FMI.
//!
//! This crate is the FMU binary and holds only what the FMUs run. The engineer's tools —
//! identification, workspace, tuning, the documentation generators — are the workspace crate
//! `pneumatic_robot_tools` (`tools/`), which computes with this crate's physics.
//!
//! "docs/model.md §x" refers to the model's specification in the repository; "eq. N" to the
//! paper the model comes from. docs/architecture.md describes the layers and the call flow.

pub mod control;
pub mod declaration;
pub mod fmi;
pub mod fmi2;
pub mod fmi3;
pub mod models;
pub mod numerics;
pub mod physics;
pub mod simulation;
pub mod ssp;

/// Every model this binary exports, as the FMI core's registry builds them: the one list
/// ([`models::for_each_model`]) handed down to the core by the boundaries, so that the core
/// never imports the models.
pub fn exported_models() -> &'static [fmi::registry::Registered] {
    use std::sync::OnceLock;
    static MODELS: OnceLock<Vec<fmi::registry::Registered>> = OnceLock::new();
    MODELS.get_or_init(|| {
        struct Collect(Vec<fmi::registry::Registered>);
        impl models::ModelVisitor for Collect {
            fn visit<M: fmi::model::FmuModel>(&mut self) {
                self.0.push(fmi::registry::Registered::of::<M>());
            }
        }
        let mut collect = Collect(Vec::new());
        models::for_each_model(&mut collect);
        collect.0
    })
}
