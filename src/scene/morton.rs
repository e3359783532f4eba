//! Morton order (to be written).
