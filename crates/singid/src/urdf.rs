//! Robots from URDF descriptions (urdf-rs).
