//! Which model an instance runs: chosen by the GUID given to `fmi2Instantiate`.

use super::instance::{Component, Instance};
use super::logging::Logger;
use super::state_machine::Interface;
use crate::fmi2::model_description::guid;
use crate::models::{for_each_model, CoSimModel, ModelVisitor};
use std::sync::OnceLock;

/// Builds a new instance of one model for one interface around the importer's logger.
pub type Constructor = fn(Logger, Interface) -> Box<dyn Component>;

struct Entry {
    guid: String,
    /// The FMI 3 instantiation token (the hash of the FMI 3 model description).
    token: String,
    identifier: &'static str,
    create: Constructor,
}

fn create<M: CoSimModel>(logger: Logger, interface: Interface) -> Box<dyn Component> {
    Box::new(Instance::<M>::new(logger, interface))
}

fn entries() -> &'static [Entry] {
    static ENTRIES: OnceLock<Vec<Entry>> = OnceLock::new();
    ENTRIES.get_or_init(|| {
        struct Collect(Vec<Entry>);
        impl ModelVisitor for Collect {
            fn visit<M: CoSimModel>(&mut self) {
                let decl = M::declaration();
                self.0.push(Entry {
                    guid: guid(decl),
                    token: crate::fmi3::model_description::instantiation_token(decl),
                    identifier: decl.info.model_identifier,
                    create: create::<M>,
                });
            }
        }
        let mut c = Collect(Vec::new());
        for_each_model(&mut c);
        c.0
    })
}

/// The constructor of the model whose GUID is `guid`, or a message listing the known ones.
pub fn constructor(guid: &str) -> Result<Constructor, String> {
    let wanted = guid.trim();
    entries()
        .iter()
        .find(|e| e.guid.eq_ignore_ascii_case(wanted))
        .map(|e| e.create)
        .ok_or_else(|| {
            let known: Vec<String> = entries().iter().map(|e| format!("{} {}", e.identifier, e.guid)).collect();
            format!(
                "GUID {guid} matches no model of this binary (known: {}); the modelDescription.xml and the binary come from different builds",
                known.join(", ")
            )
        })
}

/// The constructor of the model whose FMI 3 instantiation token is `token`.
pub fn constructor_for_token(token: &str) -> Result<Constructor, String> {
    let wanted = token.trim();
    entries()
        .iter()
        .find(|e| e.token.eq_ignore_ascii_case(wanted))
        .map(|e| e.create)
        .ok_or_else(|| {
            let known: Vec<String> = entries().iter().map(|e| format!("{} {}", e.identifier, e.token)).collect();
            format!(
                "instantiationToken {token} matches no model of this binary (known: {}); the modelDescription.xml and the binary come from different builds",
                known.join(", ")
            )
        })
}
