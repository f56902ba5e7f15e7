//! The terminal interface: state + update + view. Key events become [`app::Action`]s,
//! [`app::App::update`] changes the state without I/O, [`view::draw`] draws it. The runtime
//! wires them to the terminal, the clock and the control loop.

pub mod app;
pub mod camera_state;
pub mod guidance_state;
pub mod input;
pub mod keys;
pub mod runtime;
pub mod status_bar;
pub mod view;
