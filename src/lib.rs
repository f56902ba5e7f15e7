//! robofish: teleoperate, simulate and study a three-link carangiform robotic fish.
//!
//! The modules in layers; each uses only the layers below it (`tests/layers.rs` checks):
//!
//! 0. [`model`]: the pure physics (docs/model.md) and the operator's parameters, no I/O and no
//!    clock; [`protocol`]: the serial protocol (framing, CRC, messages), just as pure;
//!    [`platform`]: the operating system's scheduling for threads that keep time.
//! 1. [`config`]: the operator's files (the fish file, gait profiles) to validated values.
//! 2. [`control`]: operator commands to joint commands: targets, ramps, the safety state,
//!    profile playback, navigation.
//! 3. [`sim`]: running the model over time and its report; [`tank`]: the board's side of the
//!    serial link (the emulated board, the link's health).
//! 4. [`backends`]: the one trait for the simulated fish and the robot; [`recording`]: the
//!    Rerun writer thread, schema, reader and inspection; [`study`]: the paper's studies;
//!    [`vision`]: the overhead camera (frame sources, markers, the floor, the fish's pose).
//! 5. [`live`]: the [`live::Stepper`] that advances a tick, and the real-time control loop;
//!    [`optimize`]: the best gait under the servos' limits, searched on the simulator;
//!    [`tracks`]: the trackers' files (TRex, idtracker.ai, DeepLabCut, ...) on the tank's floor.
//! 6. [`tui`]: the live interface (state + update + view); [`identify`]: the simulator fitted
//!    to a measured fish from its runs (the tracks, the recordings, the model).
//! 7. [`cli`]: the command line.

pub mod backends;
pub mod cli;
pub mod config;
pub mod control;
pub mod identify;
pub mod live;
pub mod model;
pub mod optimize;
pub mod platform;
pub mod protocol;
pub mod recording;
pub mod sim;
pub mod study;
pub mod tank;
pub mod tracks;
pub mod tui;
pub mod vision;
