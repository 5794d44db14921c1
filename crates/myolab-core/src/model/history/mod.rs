//! History-dependent muscle models: Hill models extended by an element whose force depends on
//! what the muscle did before, not only on its present length, velocity and activation
//! (residual and passive force enhancement after an active stretch; issue 14).

pub mod titin;

pub use titin::{HillTitin, TitinParams};
