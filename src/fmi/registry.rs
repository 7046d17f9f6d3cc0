//! How an instance of a model is built, and the models by each standard's key. The list of
//! models comes from above (the crate root, [`crate::exported_models`]): the core knows models
//! only through [`FmuModel`]. Each standard's boundary picks the model by its own key (FMI 2.0:
//! the GUID, FMI 3.0: the instantiation token), which it derives from the declaration with its
//! own model-description code.

use super::instance::{FmuInstance, Instance};
use super::logging::Logger;
use super::model::FmuModel;
use super::state_machine::Interface;
use crate::declaration::variables::ModelDeclaration;

/// Builds a new instance of one model for one interface around the importer's logger.
pub type Constructor = fn(Logger, Interface) -> Box<dyn FmuInstance>;

/// One model: its declaration and its constructor.
pub struct Registered {
    pub declaration: &'static ModelDeclaration,
    pub create: Constructor,
}

impl Registered {
    /// The entry of the model `M`.
    pub fn of<M: FmuModel>() -> Self {
        Self {
            declaration: M::declaration(),
            create: create::<M>,
        }
    }
}

fn create<M: FmuModel>(logger: Logger, interface: Interface) -> Box<dyn FmuInstance> {
    Box::new(Instance::<M>::new(logger, interface))
}

/// A table of the models by a key of one standard (computed once by the caller).
pub struct KeyTable {
    /// What the key is called in messages ("GUID", "instantiationToken").
    what: &'static str,
    entries: Vec<(String, &'static Registered)>,
}

impl KeyTable {
    /// The table of every model of `models` under `key(declaration)`.
    pub fn new(what: &'static str, key: fn(&ModelDeclaration) -> String, models: &'static [Registered]) -> Self {
        Self {
            what,
            entries: models.iter().map(|m| (key(m.declaration), m)).collect(),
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
