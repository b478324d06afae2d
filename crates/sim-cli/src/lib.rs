//! The tiltsim host library.
#![deny(missing_docs)]
