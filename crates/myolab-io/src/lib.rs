//! # myolab-io
//!
//! Files in and out of myolab. Readers report problems with the file, line (1-based, as an
//! editor shows it), column and offending value; writers never leave a partial file where a
//! good one is expected ([`atomic`]).

pub mod atomic;
pub mod columns;
pub mod csv_source;
pub mod csvline;
pub mod ddf;
pub mod error;
pub mod input;
pub mod lever;
pub mod open;
pub mod osim;
pub mod output;
pub mod recording;
pub mod spikes;
pub mod sto;
pub mod trace_csv;
pub mod units;

pub use atomic::write_atomic;
pub use error::IoError;
