//! Boundary conditions: what holds the muscle's far end.

use crate::model::Drive;
use crate::signal::LengthProgram;
use crate::{non_negative, ParamError};

/// How the muscle's far end is held during a simulation.
#[derive(Debug, Clone, PartialEq)]
pub enum Boundary {
    /// Prescribed muscle(-tendon) length (isometric is the constant program).
    LengthControlled(LengthProgram),
    /// Isotonic contraction against the servo lever of Blümel et al. (2012).
    Isotonic(ServoLever),
}

impl Boundary {
    pub fn isometric(length_mm: f64) -> Result<Self, ParamError> {
        Ok(Self::LengthControlled(LengthProgram::constant(length_mm)?))
    }

    /// Length and velocity at `t` before any lever motion (the set length for the lever).
    pub fn initial_length_mm(&self) -> f64 {
        match self {
            Boundary::LengthControlled(p) => p.eval(0.0).0,
            Boundary::Isotonic(l) => l.set_length_mm,
        }
    }
}

/// Phase of the servo lever.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LeverMode {
    /// Muscle force below the threshold: the lever holds the set length.
    Holding,
    /// The lever delivers the threshold force and lets the muscle move.
    Yielding,
}

/// The Aurora dual-mode lever as Blümel et al. (2012, section 2.4) describe it, with the
/// exact switching rule myolab applies:
///
/// - **Holding** (start): the muscle length is the set length `L_set`. When the muscle
///   force exceeds the threshold `F_th`, the lever yields.
/// - **Yielding**: the lever applies exactly `F_th`; the muscle length is whatever the
///   elements take at that force (it shortens while the contractile force exceeds `F_th`
///   and is pulled back when it falls below). When the muscle length returns to `L_set`
///   while the contractile element lengthens, the lever holds again.
///
/// The lever itself is massless and ideal. Switching times are located by bisection to
/// 2⁻²⁰ of the output interval (about 1 ns at 1 kHz), so results do not depend on the
/// output rate. The velocity condition on the return switch prevents chattering at the
/// instant of yielding, when the length is still `L_set` but the muscle is shortening.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoLever {
    pub set_length_mm: f64,
    /// Threshold force, in the model's force unit.
    pub threshold_force: f64,
}

impl ServoLever {
    pub fn new(set_length_mm: f64, threshold_force: f64) -> Result<Self, ParamError> {
        Ok(Self {
            set_length_mm: crate::positive("set_length_mm", set_length_mm)?,
            threshold_force: non_negative("threshold_force_mn", threshold_force)?,
        })
    }

    pub fn drive(&self, mode: LeverMode) -> Drive {
        match mode {
            LeverMode::Holding => Drive::Length {
                length_mm: self.set_length_mm,
            },
            LeverMode::Yielding => Drive::Force {
                force: self.threshold_force,
            },
        }
    }

    /// Signed switching function of `mode`: the lever leaves `mode` where it becomes > 0
    /// (Holding) or >= 0 with the CE lengthening (Yielding).
    pub fn switching_value(&self, mode: LeverMode, force: f64, length_mm: f64) -> f64 {
        match mode {
            LeverMode::Holding => force - self.threshold_force,
            LeverMode::Yielding => length_mm - self.set_length_mm,
        }
    }

    pub fn wants_switch(
        &self,
        mode: LeverMode,
        force: f64,
        length_mm: f64,
        ce_velocity: f64,
    ) -> bool {
        let g = self.switching_value(mode, force, length_mm);
        match mode {
            LeverMode::Holding => g > 0.0,
            LeverMode::Yielding => g >= 0.0 && ce_velocity > 0.0,
        }
    }
}
