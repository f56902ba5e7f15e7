//! robofish: teleoperate, simulate and study a three-link carangiform robotic fish.
//!
//! Layers, data flowing down: [`model`] (pure physics), [`control`] (pure gait control and
//! navigation), [`sim`] (running the model over time and reporting), then the edges: [`config`]
//! (files), [`recording`] (Rerun) and [`cli`].

pub mod backends;
pub mod cli;
pub mod config;
pub mod control;
pub mod live;
pub mod model;
pub mod protocol;
pub mod recording;
pub mod sim;
pub mod study;
pub mod tank;
pub mod tui;
