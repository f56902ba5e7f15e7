//! The real binary in a real terminal: a tmux session to type into and read the screen of.

use std::process::Command;
use std::time::{Duration, Instant};

pub struct Tmux {
    pub session: String,
}

impl Tmux {
    /// A tmux command on this session's own server (`-L`): tests running in parallel never
    /// share a server, so one that ends cannot take another's down.
    pub fn command(&self) -> Command {
        let mut c = Command::new("tmux");
        c.args(["-L", &self.session]);
        c
    }

    /// Starts `command` in a new detached session of `width` x `height`; the pane stays open
    /// after the command ends (printing `EXIT=<code>`) so the end can be read.
    pub fn start_sized(name: &str, command: &str, width: u16, height: u16) -> Self {
        let version = Command::new("tmux").arg("-V").output();
        assert!(
            version.is_ok_and(|o| o.status.success()),
            "this test needs tmux (apt-get install tmux)"
        );
        let session = format!("robofish-{name}-{}", std::process::id());
        let status = Command::new("tmux")
            .args(["-L", &session, "-f", "/dev/null"])
            .args(["new-session", "-d", "-s", &session])
            .args(["-x", &width.to_string(), "-y", &height.to_string()])
            .arg(format!("{command}; echo EXIT=$?; sleep 30"))
            .status()
            .unwrap();
        assert!(status.success());
        Self { session }
    }

    pub fn start(name: &str, command: &str) -> Self {
        Self::start_sized(name, command, 120, 40)
    }

    /// Types keys (tmux key names), one at a time.
    pub fn keys(&self, keys: &[&str]) {
        for k in keys {
            self.send(&[k]);
            std::thread::sleep(Duration::from_millis(60));
        }
    }

    /// Types `text` literally, as fast as tmux takes it (in pieces under tmux's message size).
    pub fn type_literal(&self, text: &str) {
        let chars: Vec<char> = text.chars().collect();
        for piece in chars.chunks(8000) {
            // `--`: a text that starts with a hyphen is the text, not an option.
            self.send(&["-l", "--", &piece.iter().collect::<String>()]);
        }
    }

    fn send(&self, args: &[&str]) {
        let ok = self
            .command()
            .args(["send-keys", "-t", &self.session])
            .args(args)
            .status()
            .unwrap();
        assert!(ok.success());
    }

    /// The process id of the pane's command (the shell, or what it `exec`s).
    pub fn pane_pid(&self) -> u32 {
        self.format("#{pane_pid}").parse().expect("a pane pid")
    }

    /// Whether the pane is in the alternate screen (a full-screen program has it).
    pub fn alternate_on(&self) -> bool {
        self.format("#{alternate_on}") == "1"
    }

    fn format(&self, format: &str) -> String {
        let o = self
            .command()
            .args(["display-message", "-p", "-t", &self.session, format])
            .output()
            .unwrap();
        String::from_utf8_lossy(&o.stdout).trim().to_string()
    }

    /// Closes the terminal under the program, as a closed window or a dropped ssh session does
    /// (the program gets SIGHUP).
    pub fn hang_up(&self) {
        let _ = self
            .command()
            .arg("kill-server")
            .stderr(std::process::Stdio::null())
            .status();
    }

    pub fn screen(&self) -> String {
        let o = self
            .command()
            .args(["capture-pane", "-p", "-t", &self.session])
            .output()
            .unwrap();
        String::from_utf8_lossy(&o.stdout).into_owned()
    }

    /// Arms the fish in a live session (`a`, confirmed with `y`) and waits for the status bar,
    /// the screen's first line, to say ARMED.
    pub fn arm(&self) {
        self.keys(&["a"]);
        self.wait_for("Arm the fish?");
        self.keys(&["y"]);
        self.wait_until("armed", Duration::from_secs(40), |s| {
            armed(s.lines().next().unwrap_or(""))
        });
    }

    pub fn wait_for(&self, needle: &str) -> String {
        self.wait_for_within(needle, Duration::from_secs(20))
    }

    pub fn wait_for_within(&self, needle: &str, limit: Duration) -> String {
        self.wait_until(needle, limit, |s| s.contains(needle))
    }

    /// Waits until the screen satisfies `done` (`what` names it in the failure).
    pub fn wait_until(
        &self,
        what: &str,
        limit: Duration,
        mut done: impl FnMut(&str) -> bool,
    ) -> String {
        let needle = what;
        let start = Instant::now();
        loop {
            let s = self.screen();
            if done(&s) {
                return s;
            }
            assert!(
                start.elapsed() < limit,
                "'{needle}' never appeared; the screen:\n{s}"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        self.hang_up();
    }
}

/// Whether a screen's text says the fish is armed: "ARMED", and not "DISARMED" (which holds
/// the word), so that a key sent next finds the fish armed.
pub fn armed(text: &str) -> bool {
    text.contains("ARMED") && !text.contains("DISARMED")
}
