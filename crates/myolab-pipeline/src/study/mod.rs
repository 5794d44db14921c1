//! The papers' studies: configuration, run (resumable, through `myolab-study`'s runner) and
//! the folder of results, tables and figures each writes.

pub mod bluemel;
pub mod perreault;
