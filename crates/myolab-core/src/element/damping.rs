//! Damping elements.

use super::{Damping, Eval};
use crate::{positive, ParamError};
use serde::{Deserialize, Serialize};

/// Linear damper with separate coefficients for shortening and lengthening, as in Blümel et
/// al. (2012), section 2.4: 0.0015 s/mm while the element shortens and 0.045 s/mm while it
/// lengthens ("because muscles do not resist compression").
///
/// `F_D = d(v)·v`, `v` in mm/s (lengthening positive), `F_D` in units of F_max, so a
/// coefficient is in F_max·s/mm. The force is continuous at `v = 0`; its slope jumps there.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AsymmetricDamper {
    shortening: f64,
    lengthening: f64,
}

impl AsymmetricDamper {
    pub fn new(shortening: f64, lengthening: f64) -> Result<Self, ParamError> {
        Ok(Self {
            shortening: positive("damping_shortening_s_per_mm", shortening)?,
            lengthening: positive("damping_lengthening_s_per_mm", lengthening)?,
        })
    }
    pub fn shortening(&self) -> f64 {
        self.shortening
    }
    pub fn lengthening(&self) -> f64 {
        self.lengthening
    }
    /// The coefficient in force on the side of `v`.
    pub fn coefficient(&self, velocity: f64) -> f64 {
        if velocity < 0.0 {
            self.shortening
        } else {
            self.lengthening
        }
    }
}

impl Damping for AsymmetricDamper {
    fn damping_force(&self, velocity: f64) -> Eval {
        let d = self.coefficient(velocity);
        Eval::new(d * velocity, d)
    }
}
