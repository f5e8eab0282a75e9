//! In-process closed loop on a simulated clock: CMAC-BLF controller, plant simulation and setpoint generators.
