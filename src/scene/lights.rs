//! Emissive triangles (to be written).
