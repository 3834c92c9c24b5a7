//! Hand and object models, materials and the file formats that describe them.
