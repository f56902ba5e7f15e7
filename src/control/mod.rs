//! Pure control: what the fish is told to do, as a function of time and observations.

pub mod navigation;
