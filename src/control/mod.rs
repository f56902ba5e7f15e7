//! Pure control: what the fish is told to do, as a function of time and observations.

pub mod approach;
pub mod controller;
pub mod fence_keeper;
pub mod geofence;
pub mod guidance;
pub mod navigation;

pub use controller::{
    ControlEvent, Controller, OperatorCommand, Param, ProfileCue, Safety, TickCommand,
};
