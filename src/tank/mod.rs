//! The robot at the tank: the board's state machine as the emulator runs it, the emulator on a
//! pseudo-terminal, the real firmware on a simulated Uno ([`avr`]), and the link's health as the
//! host sees it.

pub mod avr;
pub mod board;
pub mod emulator;
pub mod fish_limits;
pub mod link;
pub mod pty_board;
