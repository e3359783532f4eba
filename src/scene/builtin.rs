//! Built-in scenes (to be written).
