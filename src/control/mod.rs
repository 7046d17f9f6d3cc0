//! The paper's controller and observer (docs/model.md §4, paper §3.2, §4, §6): inverse kinematics,
//! Kalman friction observer, flatness-based angle and force control, force allocation,
//! mass-flow law and trajectories; and the other laws of docs/model.md §4.1 (sliding mode,
//! backstepping) with the controller's full rigid-body model. Nothing in here knows about FMI.

pub mod allocation;
pub mod backstepping;
pub mod body_model;
pub mod controller;
pub mod flatness;
pub mod inverse_kinematics;
pub mod kalman;
pub mod law;
pub mod mass_flow;
pub mod sliding_mode;
pub mod trajectory;
