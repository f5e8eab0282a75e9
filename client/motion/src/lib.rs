//! Motion model: DMPs (eq. 1-6) learned from several demonstrations by GMM/GMR (eq. 7-12) and FGMM with its regression (eq. 13-21), and inverse kinematics; no IPC.
