//! lfd-plant: the Baxter arm simulator process, serving state and taking torque commands over iceoryx2.

fn main() {}
