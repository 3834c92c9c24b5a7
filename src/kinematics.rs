//! Forward kinematics: joint values and a wrist pose to link poses.
