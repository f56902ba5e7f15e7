//! A board as a separate process, as an operator runs one without hardware: `robofish
//! emulate --path PORT` (with `--firmware ELF`, the compiled firmware in simavr), killed when
//! the test ends, failing or not. A board left running, the simulated AVR above all, takes a
//! core from every test after it.

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

/// How long a board may take to publish its port.
const PORT_LIMIT: Duration = Duration::from_secs(40);

/// The board's process; dropping it kills it.
pub struct BoardProcess(Child);

impl BoardProcess {
    /// Starts a board on a pseudo-terminal published at `port`, and waits for the port.
    pub fn start(port: &Path, firmware: Option<&Path>) -> BoardProcess {
        let mut c = Command::new(env!("CARGO_BIN_EXE_robofish"));
        c.args(["emulate", "--path"]).arg(port);
        if let Some(elf) = firmware {
            c.arg("--firmware").arg(elf);
        }
        let child = c
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("run robofish emulate");
        let board = BoardProcess(child);
        super::wait_until("the board's port", PORT_LIMIT, || port.exists());
        board
    }
}

impl Drop for BoardProcess {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}
