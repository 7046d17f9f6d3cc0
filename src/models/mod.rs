//! The FMUs as thin descriptions: each declares its variables and wires the physics (and, for
//! the controller FMUs, the control modules) to them. Nothing here knows about the C ABI.

pub mod closed_loop;
pub mod controller;
pub mod parameters;
pub mod plant;
pub mod units;

use crate::declaration::variables::ModelDeclaration;
use crate::fmi::model::FmuModel;

/// Something done for each model type this library exports (the one list of models: the FMI
/// layer's instantiation, `cargo xtask fmu` and the tests all go through it).
pub trait ModelVisitor {
    fn visit<M: FmuModel>(&mut self);
}

/// Calls `visitor.visit::<M>()` for every exported model.
pub fn for_each_model<V: ModelVisitor>(visitor: &mut V) {
    visitor.visit::<plant::PlantModel>();
    visitor.visit::<controller::ControllerModel>();
    visitor.visit::<closed_loop::ClosedLoopModel>();
}

/// The first declaration (the plant's) with the start value of its first parameter moved by
/// one: a declaration that must name itself differently (GUID, instantiation token).
#[cfg(test)]
pub fn plant_declaration_with_a_start_changed() -> ModelDeclaration {
    let mut changed = all_declarations()[0].clone();
    let parameter = changed
        .variables
        .iter_mut()
        .find(|v| v.start.is_some() && v.causality == crate::declaration::variables::Causality::Parameter)
        .expect("the plant has parameters with start values");
    parameter.start = parameter.start.map(|start| start + 1.0);
    changed
}

/// The declarations of every FMU this library exports.
pub fn all_declarations() -> Vec<&'static ModelDeclaration> {
    struct Collect(Vec<&'static ModelDeclaration>);
    impl ModelVisitor for Collect {
        fn visit<M: FmuModel>(&mut self) {
            self.0.push(M::declaration());
        }
    }
    let mut c = Collect(Vec::new());
    for_each_model(&mut c);
    c.0
}
