//! lfd-client: streams DMP-generated joint setpoints to lfdd and applies goal updates.

fn main() {}
