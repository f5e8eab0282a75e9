//! Inverse kinematics of the 7-joint arm (damped least squares within joint limits); no IPC.
