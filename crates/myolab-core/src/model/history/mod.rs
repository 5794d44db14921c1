//! History-dependent muscle models: Hill models extended by an element whose force depends on
//! what the muscle did before, not only on its present length, velocity and activation
//! (residual and passive force enhancement after an active stretch; issue 14). Two families:
//! a mechanism ([`titin`]: titin that binds while active) and a phenomenological extension
//! ([`enhancement`]: the active force scaled by the stretch and the shortening work it has
//! seen).

pub mod enhancement;
pub mod titin;

pub use enhancement::{EnhancementParams, HillEnhanced};
pub use titin::{HillTitin, TitinParams};

use crate::ParamError;

/// A history element beside the two-element model, one per family, with its parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum History {
    /// `kind = "two_element_titin"`: [`HillTitin`].
    Titin(TitinParams),
    /// `kind = "two_element_enhanced"`: [`HillEnhanced`].
    Enhancement(EnhancementParams),
}

impl History {
    /// The model kind it makes with the two-element model (the `[model] kind` key).
    pub fn kind(&self) -> &'static str {
        match self {
            History::Titin(_) => "two_element_titin",
            History::Enhancement(_) => "two_element_enhanced",
        }
    }

    /// Its parameters' names.
    pub fn names(&self) -> &'static [&'static str] {
        match self {
            History::Titin(_) => &TitinParams::NAMES,
            History::Enhancement(_) => &EnhancementParams::NAMES,
        }
    }

    pub fn get(&self, name: &str) -> Option<f64> {
        match self {
            History::Titin(p) => p.get(name),
            History::Enhancement(p) => p.get(name),
        }
    }

    pub fn field_mut(&mut self, name: &str) -> Option<&mut f64> {
        match self {
            History::Titin(p) => p.field_mut(name),
            History::Enhancement(p) => p.field_mut(name),
        }
    }

    pub fn check(&self) -> Result<(), ParamError> {
        match self {
            History::Titin(p) => p.check(),
            History::Enhancement(p) => p.check(),
        }
    }
}
