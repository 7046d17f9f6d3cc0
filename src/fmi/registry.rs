//! The models of this binary and how an instance of one is built. Each standard's boundary
//! picks the model by its own key (FMI 2.0: the GUID, FMI 3.0: the instantiation token), which
//! it derives from the declaration with its own model-description code.

use super::instance::{FmuInstance, Instance};
use super::logging::Logger;
use super::model::FmuModel;
use super::state_machine::Interface;
use crate::models::variables::ModelDeclaration;
use crate::models::{for_each_model, ModelVisitor};
use std::sync::OnceLock;

/// Builds a new instance of one model for one interface around the importer's logger.
pub type Constructor = fn(Logger, Interface) -> Box<dyn FmuInstance>;

/// One model: its declaration and its constructor.
pub struct Registered {
    pub declaration: &'static ModelDeclaration,
    pub create: Constructor,
}

fn create<M: FmuModel>(logger: Logger, interface: Interface) -> Box<dyn FmuInstance> {
    Box::new(Instance::<M>::new(logger, interface))
}

/// Every model of this binary, in the order of [`for_each_model`].
pub fn models() -> &'static [Registered] {
    static MODELS: OnceLock<Vec<Registered>> = OnceLock::new();
    MODELS.get_or_init(|| {
        struct Collect(Vec<Registered>);
        impl ModelVisitor for Collect {
            fn visit<M: FmuModel>(&mut self) {
                self.0.push(Registered {
                    declaration: M::declaration(),
                    create: create::<M>,
                });
            }
        }
        let mut c = Collect(Vec::new());
        for_each_model(&mut c);
        c.0
    })
}

/// A table of the models by a key of one standard (computed once by the caller).
pub struct KeyTable {
    /// What the key is called in messages ("GUID", "instantiationToken").
    what: &'static str,
    entries: Vec<(String, &'static Registered)>,
}

impl KeyTable {
    /// The table of every model under `key(declaration)`.
    pub fn new(what: &'static str, key: fn(&ModelDeclaration) -> String) -> Self {
        Self {
            what,
            entries: models().iter().map(|m| (key(m.declaration), m)).collect(),
        }
    }

    /// The constructor of the model whose key is `key` (compared without regard to case and
    /// surrounding blanks), or a message listing the known ones.
    pub fn constructor(&self, key: &str) -> Result<Constructor, String> {
        let wanted = key.trim();
        self.entries
            .iter()
            .find(|(k, _)| k.eq_ignore_ascii_case(wanted))
            .map(|(_, m)| m.create)
            .ok_or_else(|| {
                let known: Vec<String> = self
                    .entries
                    .iter()
                    .map(|(k, m)| format!("{} {k}", m.declaration.info.model_identifier))
                    .collect();
                format!(
                    "{} {key} matches no model of this binary (known: {}); the modelDescription.xml and the binary come from different builds",
                    self.what,
                    known.join(", ")
                )
            })
    }
}
