//! Grasp quality: friction pyramids, wrenches, the 6-D hull, force closure, ε and v.
