//! Criterion benches of the per-tick model functions (placeholder filled below).
fn main() {}
