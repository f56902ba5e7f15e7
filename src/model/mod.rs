#![warn(missing_docs)]
//! The pure model of the fish: no I/O, no clock. Time is always a parameter.

pub mod angle;
pub mod chord_fit;
pub mod command;
pub mod dynamics;
pub mod fish;
pub mod fish_model;
pub mod gait;
pub mod hydro;
pub mod jet;
pub mod kinematics;
pub mod phase_table;
pub mod scalar;
pub mod servo;
pub mod settings;
pub mod state;
pub mod time_scales;
pub mod wave;

pub use fish::{Fish, GaitParams};
pub use fish_model::{Evaluation, FishModel, PrescribedCommand, StepInputs};
pub use gait::{GaitKind, GaitShape, ShapeParams};
pub use hydro::HydroModel;
pub use kinematics::Vec2;
pub use servo::ServoModel;
pub use settings::{OperatorLimits, Param, SwimSettings};
pub use state::State;
