//! The robot at the tank: the board's state machine as the emulator runs it, the emulator on a
//! pseudo-terminal, and the link's health as the host sees it.

pub mod board;
pub mod emulator;
pub mod fish_limits;
pub mod link;
