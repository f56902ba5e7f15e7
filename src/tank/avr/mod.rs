//! The robot's own firmware, compiled for the ATmega328P, running in a simulated Uno (simavr):
//! its UART behind a pseudo-terminal the host opens like the USB board, its servo pins watched
//! edge by edge in simulated time. The [`pin_meter`] is plain Rust and always built; the
//! simulator itself needs the `firmware-sim` feature (and Debian's `libsimavr-dev`).

pub mod pin_meter;

#[cfg(feature = "firmware-sim")]
pub mod board;
#[cfg(feature = "firmware-sim")]
mod mcu;

/// The Uno's clock.
pub const CPU_HZ: u64 = 16_000_000;

/// Simulated cycles to nanoseconds (one cycle is 62.5 ns).
pub fn cycles_to_ns(cycles: u64) -> u64 {
    cycles * 125 / 2
}

/// An ELF larger than this is not an Uno's firmware (its flash is 32 KB; debug sections add some).
pub const MAX_ELF_BYTES: u64 = 4 << 20;
/// `e_machine` of an AVR ELF.
const EM_AVR: u16 = 83;

/// Checks that `path` is a firmware image the simulator can load: a regular file of at most
/// [`MAX_ELF_BYTES`], a 32-bit little-endian ELF for the AVR. The message says what it is not.
pub fn check_firmware_elf(path: &std::path::Path) -> Result<(), String> {
    use std::io::Read;
    let name = path.display();
    let meta = std::fs::metadata(path).map_err(|e| format!("{name}: {e}"))?;
    if !meta.is_file() {
        return Err(format!(
            "{name}: not a regular file (give the firmware's .elf)"
        ));
    }
    if meta.len() > MAX_ELF_BYTES {
        return Err(format!(
            "{name}: {} bytes, more than any Uno firmware (at most {MAX_ELF_BYTES})",
            meta.len()
        ));
    }
    let mut header = [0u8; 20];
    let mut f = std::fs::File::open(path).map_err(|e| format!("{name}: {e}"))?;
    let n = f.read(&mut header).map_err(|e| format!("{name}: {e}"))?;
    if n < header.len() || &header[..4] != b"\x7fELF" {
        return Err(format!(
            "{name}: not an ELF file (build one with `make -C firmware`: firmware/build/robofish.elf; a .hex will not do)"
        ));
    }
    let machine = u16::from_le_bytes([header[18], header[19]]);
    if header[4] != 1 || header[5] != 1 || machine != EM_AVR {
        return Err(format!(
            "{name}: an ELF for machine {machine}, not for the AVR ({EM_AVR}): build the firmware with `make -C firmware`"
        ));
    }
    Ok(())
}
