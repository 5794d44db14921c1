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
