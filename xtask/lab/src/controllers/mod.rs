//! The example controllers, written against the generated crate's public API as a user's would
//! be: the paper's carrying task (`carry`).

pub mod carry;
