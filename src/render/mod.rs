//! Pictures and 3-D exports of grasps, hull slices and quality surfaces.
