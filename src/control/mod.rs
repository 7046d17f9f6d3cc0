//! The paper's controller and observer (SPEC §4, paper §3.2, §4, §6): inverse kinematics,
//! Kalman friction observer, flatness-based angle and force control, force allocation,
//! mass-flow law and trajectories. Nothing in here knows about FMI.

pub mod allocation;
pub mod controller;
pub mod flatness;
pub mod inverse_kinematics;
pub mod kalman;
pub mod mass_flow;
pub mod trajectory;
