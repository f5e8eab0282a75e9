//! The Baxter plant simulation: eq. 22 plus the dynamics the controller is not told about, integrated with sub-steps; no IPC.
