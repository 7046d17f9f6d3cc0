//! The recovery and controller tables of docs/calibration.md (`cargo xtask calibrate --study`).
