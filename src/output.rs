//! EXR/PNG output (to be written).
