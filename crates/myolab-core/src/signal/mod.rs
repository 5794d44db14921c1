//! Inputs of a simulation: stimulation (spike times, turned into an excitation signal) and
//! muscle length programs.

pub mod excitation;
pub mod length;
pub mod smooth;
pub mod spikes;

pub use excitation::Excitation;
pub use length::LengthProgram;
pub use spikes::SpikeTrain;
