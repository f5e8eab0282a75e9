//! lfdd: the hard 1 kHz CMAC-BLF torque loop over iceoryx2.

fn main() {}
