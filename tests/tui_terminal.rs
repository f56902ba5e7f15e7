//! The live interface gives the terminal back on every way out: an early error after it took
//! the terminal (forced at each step with `ROBOFISH_TEST_FAULT`), a panic, SIGINT and SIGTERM;
//! a closed terminal (SIGHUP) still e-stops and finishes the recording. Below 80x24 the safety
//! state stays on screen. The real binary in tmux.

mod common;

use common::tmux::Tmux;
use common::wait_until;
use robofish::recording::reader::RecordingData;
use std::time::Duration;

const LIMIT: Duration = Duration::from_secs(30);

fn robofish() -> &'static str {
    env!("CARGO_BIN_EXE_robofish")
}

/// The shell's own view of the terminal after the program ended: `stty -a` and the alternate
/// screen. Echo and canonical mode must be back, the alternate screen left.
fn assert_restored(tmux: &Tmux, what: &str) {
    let screen = tmux.wait_for("TERMINAL:");
    let stty: String = screen
        .lines()
        .skip_while(|l| !l.starts_with("TERMINAL:"))
        .collect::<Vec<_>>()
        .join(" ");
    for flag in ["icanon", "echo", "isig"] {
        assert!(
            stty.split_whitespace().any(|w| w == flag),
            "{what}: `{flag}` is not back: {stty}\n{screen}"
        );
    }
    assert!(
        !tmux.alternate_on(),
        "{what}: still in the alternate screen"
    );
}

/// `command` in tmux, then the terminal's state printed by the shell.
fn run_then_stty(name: &str, command: &str) -> Tmux {
    Tmux::start(
        name,
        &format!("{command}; echo RC=$?; echo TERMINAL: $(stty -a | tr '\\n' ' ')"),
    )
}

#[test]
#[cfg_attr(
    not(feature = "test-hooks"),
    ignore = "forced through a test hook: run with the README's test command \
              (--features firmware-sim,test-hooks)"
)]
fn an_early_error_after_the_terminal_is_taken_gives_it_back() {
    let dir = common::temp_dir("tui-faults");
    for (fault, says) in [
        ("input", "ROBOFISH_TEST_FAULT=input"),
        ("draw", "ROBOFISH_TEST_FAULT=draw"),
        ("panic", "panicked"),
    ] {
        let rrd = dir.join(format!("{fault}.rrd"));
        let tmux = run_then_stty(
            &format!("fault-{fault}"),
            &format!(
                "cd {} && ROBOFISH_TEST_FAULT={fault} {} sim --record {} 2>err.txt",
                dir.display(),
                robofish(),
                rrd.display()
            ),
        );
        assert_restored(&tmux, fault);
        let screen = tmux.screen();
        assert!(
            !screen.contains("RC=0"),
            "{fault}: the failure is the exit code: {screen}"
        );
        let err = std::fs::read_to_string(dir.join("err.txt")).unwrap();
        assert!(err.contains(says), "{fault}: {err}");
        // The recording is finished all the same (a panic unwinds through its guard).
        let data = RecordingData::read(&rrd).unwrap();
        assert!(data.damage.is_none(), "{fault}: {:?}", data.damage);
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn sigint_and_sigterm_e_stop_finish_the_recording_and_give_the_terminal_back() {
    let dir = common::temp_dir("tui-signals");
    for sig in ["INT", "TERM"] {
        let rrd = dir.join(format!("{sig}.rrd"));
        let tmux = run_then_stty(
            &format!("signal-{sig}"),
            &format!("{} sim --record {}", robofish(), rrd.display()),
        );
        tmux.wait_for("DISARMED");
        tmux.keys(&["a"]);
        tmux.wait_for("Arm the fish?");
        tmux.keys(&["y"]);
        tmux.wait_for("ARMED");
        let pid = robofish_pid(&tmux);
        common::signal(pid, sig);
        assert_restored(&tmux, sig);
        // Finished properly, and said as a process a signal ended: 128 + its number.
        let rc = if sig == "INT" { "RC=130" } else { "RC=143" };
        assert!(tmux.screen().contains(rc), "{}", tmux.screen());
        let events = events(&rrd);
        assert!(
            events
                .iter()
                .any(|e| e.starts_with(&format!("SIG{sig}: E-STOP"))),
            "{events:?}"
        );
        assert!(events.iter().any(|e| e.starts_with("E-STOP")), "{events:?}");
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_closed_terminal_e_stops_and_finishes_the_recording() {
    let dir = common::temp_dir("tui-hangup");
    let rrd = dir.join("hup.rrd");
    let tmux = Tmux::start(
        "hangup",
        &format!("exec {} sim --record {}", robofish(), rrd.display()),
    );
    tmux.wait_for("DISARMED");
    tmux.keys(&["a"]);
    tmux.wait_for("Arm the fish?");
    tmux.keys(&["y"]);
    tmux.wait_for("ARMED");
    let pid = tmux.pane_pid();
    tmux.hang_up();
    wait_until("robofish to end after the hang-up", LIMIT, || {
        // SAFETY: signal 0 only asks whether the process exists.
        unsafe { libc::kill(pid as i32, 0) != 0 }
    });
    let data = RecordingData::read(&rrd).unwrap();
    assert!(data.damage.is_none(), "{:?}", data.damage);
    let events = events(&rrd);
    assert!(
        events
            .iter()
            .any(|e| e.contains("E-STOP and the session ends")),
        "the reason is recorded: {events:?}"
    );
    assert!(
        events.iter().any(|e| e.starts_with("E-STOP:")),
        "{events:?}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn below_80x24_the_safety_state_stays_on_screen() {
    for (w, h) in [(40u16, 10u16), (20, 8), (12, 3)] {
        let tmux = Tmux::start_sized(
            &format!("small-{w}x{h}"),
            &format!("{} sim --no-record", robofish()),
            w,
            h,
        );
        let s = tmux.wait_for("DISARMED");
        assert!(s.lines().next().unwrap_or("").contains("DISARMED"), "{s}");
        tmux.keys(&["Space"]);
        let s = tmux.wait_for("E-STOP");
        assert!(s.lines().next().unwrap_or("").contains("E-STOP"), "{s}");
        tmux.keys(&["q"]);
        tmux.wait_for("EXIT=0");
    }
}

/// The robofish process under the shell of the pane.
fn robofish_pid(tmux: &Tmux) -> u32 {
    let shell = tmux.pane_pid();
    let mut pid = None;
    wait_until("robofish under the pane's shell", LIMIT, || {
        let o = std::process::Command::new("pgrep")
            .args(["-P", &shell.to_string()])
            .output()
            .unwrap();
        pid = String::from_utf8_lossy(&o.stdout)
            .lines()
            .next()
            .and_then(|l| l.trim().parse().ok());
        pid.is_some()
    });
    pid.unwrap()
}

fn events(rrd: &std::path::Path) -> Vec<String> {
    RecordingData::read(rrd)
        .unwrap()
        .text_log("/events", "time")
        .into_iter()
        .map(|(_, t)| t)
        .collect()
}
