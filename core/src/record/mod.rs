//! Cycle records and their MCAP schemas and encodings.

mod cycle;

pub use cycle::CycleRecord;
