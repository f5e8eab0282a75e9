//! Serial-arm robot model from a URDF: forward kinematics, Jacobians and rigid-body dynamics (RNEA, CRBA, forward dynamics), allocation-free.
