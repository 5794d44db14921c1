//! OpenSim 4.6's muscles, reimplemented and tested equal to OpenSim's own outputs
//! (`tests/opensim_*_parity.rs`): Thelen2003Muscle, Millard2012EquilibriumMuscle and
//! DeGrooteFregly2016Muscle.
//!
//! Dependencies run one way: [`common`] (activation, pennation, the [`common::OpenSimMuscle`]
//! trait) ← the muscles; [`millard_curves`] ← [`elements`] (the curves as myolab elements) ←
//! [`millard`].

pub mod common;
pub mod degroote;
pub mod elements;
pub mod millard;
pub mod millard_curves;
pub mod thelen;
