//! The adaptive CMAC neural network (eq. 24-25) inside the barrier-Lyapunov control law (eq. 26-48); no IPC.
