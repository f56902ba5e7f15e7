//! Other work on the machine, as a second build would make it: busy processes, one a core,
//! at the test's own priority, stopped when dropped (and with the test, whatever ends it).

use std::os::unix::process::CommandExt;
use std::process::{Child, Command};

/// `cores` busy processes in one process group, until dropped.
pub struct CpuLoad(Child);

impl CpuLoad {
    pub fn start(cores: usize) -> Self {
        let busy = vec!["yes > /dev/null &"; cores].join(" ");
        CpuLoad(
            Command::new("sh")
                .args(["-c", &format!("{busy} wait")])
                .process_group(0)
                .spawn()
                .expect("sh"),
        )
    }
}

impl Drop for CpuLoad {
    fn drop(&mut self) {
        // The whole group: the shell and each of its `yes`.
        // SAFETY: a signal to the process group this struct started.
        unsafe { libc::kill(-(self.0.id() as i32), libc::SIGTERM) };
        let _ = self.0.wait();
    }
}
