//! The simulated ATmega328P: a safe face on `firmware/sim/simavr_shim.c`, which runs simavr's
//! core and records the board's UART bytes, its pin-9/pin-10 edges and its resets.

use std::ffi::{CString, c_char, c_int};
use std::path::Path;

#[repr(C)]
struct RawSim {
    _private: [u8; 0],
}

#[repr(C)]
#[derive(Clone, Copy, Default)]
struct RawEvent {
    cycle: u64,
    kind: u32,
    value: u32,
}

unsafe extern "C" {
    fn rf_sim_new(elf: *const c_char, err: *mut c_char, err_len: usize) -> *mut RawSim;
    fn rf_sim_free(sim: *mut RawSim);
    fn rf_sim_cycle(sim: *const RawSim) -> u64;
    fn rf_sim_run_until(sim: *mut RawSim, cycle: u64) -> c_int;
    fn rf_sim_uart_ready(sim: *const RawSim) -> c_int;
    fn rf_sim_uart_push(sim: *mut RawSim, byte: u8);
    fn rf_sim_drain(sim: *mut RawSim, out: *mut RawEvent, max: usize) -> usize;
    fn rf_sim_min_sp(sim: *const RawSim) -> u16;
    fn rf_sim_ramend(sim: *const RawSim) -> u16;
}

/// What the simulated board did, at a simulated cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum McuEvent {
    /// A byte the board transmitted on UART0.
    Transmitted(u8),
    /// Pin 9 (index 0) or pin 10 (index 1) went high or low.
    Pin { pin: usize, high: bool },
    /// The core restarted at address 0 (the AVR watchdog reset it).
    Reset,
}

pub struct Mcu {
    raw: *mut RawSim,
    events: Vec<RawEvent>,
}

// The simulator is used by one thread at a time; nothing in it is tied to the thread that made it.
unsafe impl Send for Mcu {}

impl Mcu {
    /// Loads an ELF into a fresh ATmega328P at 16 MHz, from power-on.
    pub fn load(elf: &Path) -> Result<Self, String> {
        let path = CString::new(elf.as_os_str().as_encoded_bytes())
            .map_err(|_| format!("{}: a path with a zero byte", elf.display()))?;
        let mut err = [0 as c_char; 256];
        // SAFETY: both buffers outlive the call, and err's length is passed with it.
        let raw = unsafe { rf_sim_new(path.as_ptr(), err.as_mut_ptr(), err.len()) };
        if raw.is_null() {
            // SAFETY: the shim wrote a NUL-terminated message into err.
            let msg = unsafe { std::ffi::CStr::from_ptr(err.as_ptr()) };
            return Err(msg.to_string_lossy().into_owned());
        }
        Ok(Self {
            raw,
            events: vec![RawEvent::default(); 4096],
        })
    }

    pub fn cycle(&self) -> u64 {
        // SAFETY: raw is a live simulator until drop.
        unsafe { rf_sim_cycle(self.raw) }
    }

    /// Runs to `cycle`; an error if the core stopped (it crashed or left its program).
    pub fn run_until(&mut self, cycle: u64) -> Result<(), String> {
        // SAFETY: raw is a live simulator until drop.
        match unsafe { rf_sim_run_until(self.raw, cycle) } {
            0 => Ok(()),
            state => Err(format!(
                "the simulated core stopped (simavr state {state}) at cycle {}",
                self.cycle()
            )),
        }
    }

    /// Whether UART0's receive FIFO takes a byte now.
    pub fn uart_ready(&self) -> bool {
        // SAFETY: raw is a live simulator until drop.
        unsafe { rf_sim_uart_ready(self.raw) != 0 }
    }

    /// A byte arriving on UART0's RX line.
    pub fn uart_push(&mut self, byte: u8) {
        // SAFETY: raw is a live simulator until drop.
        unsafe { rf_sim_uart_push(self.raw, byte) }
    }

    /// Everything recorded since the last call, oldest first, with its cycle.
    pub fn drain(&mut self, out: &mut Vec<(u64, McuEvent)>) {
        loop {
            // SAFETY: events has events.len() slots for the shim to fill.
            let n = unsafe { rf_sim_drain(self.raw, self.events.as_mut_ptr(), self.events.len()) };
            for e in &self.events[..n] {
                let event = match e.kind {
                    0 => McuEvent::Transmitted(e.value as u8),
                    1 | 2 => McuEvent::Pin {
                        pin: e.kind as usize - 1,
                        high: e.value != 0,
                    },
                    _ => McuEvent::Reset,
                };
                out.push((e.cycle, event));
            }
            if n < self.events.len() {
                return;
            }
        }
    }

    /// The most stack the program has used since power-on: the top of RAM less the lowest
    /// stack pointer seen, checked after every instruction.
    pub fn peak_stack_bytes(&self) -> u16 {
        // SAFETY: raw is a live simulator until drop.
        unsafe { rf_sim_ramend(self.raw) - rf_sim_min_sp(self.raw) }
    }
}

impl Drop for Mcu {
    fn drop(&mut self) {
        // SAFETY: raw came from rf_sim_new and is freed once.
        unsafe { rf_sim_free(self.raw) }
    }
}
