//! The `tiltsim` command.
fn main() {}
