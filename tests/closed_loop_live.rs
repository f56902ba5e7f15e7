//! The closed loop in the live interface, the real binary in tmux, steered from the synthetic
//! camera's poses (docs/navigation.md): `sim --camera synthetic --goal X,Y`, and `tank
//! --camera synthetic --goal X,Y` against the Rust emulator and against the firmware in
//! simavr. `H` holds the measured heading, `G` swims to the goal; a steering key gives the
//! steering back; Space is E-STOP from each mode.

mod common;

use common::tmux::Tmux;
use common::{temp_dir, wait_until};
use robofish::recording::entities;
use robofish::recording::reader::RecordingData;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

const LIMIT: Duration = Duration::from_secs(40);

/// One session at a time: two synthetic cameras rendering 1080p frames on two cores film at
/// 4 fps, and the loop rightly calls a fish measured that seldom lost (no pose for 0.5 s).
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn one_at_a_time() -> std::sync::MutexGuard<'static, ()> {
    ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner())
}
const BIN: &str = env!("CARGO_BIN_EXE_robofish");

/// The board's process, killed when the test ends, panicking or not (a board left running,
/// the firmware's simulated AVR above all, would slow every test after it).
struct Board(Child);

impl Drop for Board {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn board(port: &Path, firmware: Option<&Path>) -> Board {
    let mut c = Command::new(BIN);
    c.args(["emulate", "--path"]).arg(port);
    if let Some(elf) = firmware {
        c.arg("--firmware").arg(elf);
    }
    let child = c
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_until("the board's port", LIMIT, || port.exists());
    Board(child)
}

fn arm(tmux: &Tmux) {
    tmux.keys(&["a"]);
    tmux.wait_for("Arm the fish?");
    tmux.keys(&["y"]);
    tmux.wait_until("armed", LIMIT, |s| status(s).contains("ARMED"));
}

/// The status bar: the screen's first line.
fn status(screen: &str) -> &str {
    screen.lines().next().unwrap_or("")
}

/// Arms, waits for the camera to find the fish, and drives the loop through each mode:
/// heading hold, taken back by a steering key, held again and E-STOPped; the goal, reached
/// or not, E-STOPped; re-armed, MANUAL again.
fn drive_the_loop(tmux: &Tmux) {
    tmux.wait_for("closed loop: H holds the heading");
    arm(tmux);
    tmux.wait_until("the measured fish", LIMIT, |s| {
        s.contains("MEASURED (green)") && s.contains("model, goal")
    });
    // Heading hold on the measured heading.
    tmux.keys(&["H"]);
    let s = tmux.wait_until("the hold on screen", LIMIT, |s| {
        status(s).contains("LOOP HOLD")
    });
    assert!(s.contains("loop: HOLD"), "{s}");
    // A steering key gives the steering back.
    tmux.keys(&["Left"]);
    let s = tmux.wait_until("the operator taking over", LIMIT, |s| {
        !status(s).contains("LOOP") && s.contains("-> MANUAL (the operator's key)")
    });
    assert!(status(&s).contains("ARMED"), "{s}");
    // Held again, then Space: E-STOP, and the loop is the operator's.
    tmux.keys(&["H"]);
    tmux.wait_until("the hold again", LIMIT, |s| status(s).contains("LOOP HOLD"));
    tmux.keys(&["Space"]);
    let s = tmux.wait_until("E-STOP from the hold", LIMIT, |s| {
        status(s).contains("E-STOP") && !status(s).contains("LOOP")
    });
    assert!(s.contains("MANUAL"), "{s}");
    // Armed again: to the goal, then Space from the route.
    arm(tmux);
    tmux.keys(&["G"]);
    let s = tmux.wait_until("the route on screen", LIMIT, |s| {
        status(s).contains("LOOP ROUTE 1/1") || status(s).contains("LOOP ARRIVED")
    });
    assert!(s.contains("on the tank's floor"), "{s}");
    tmux.wait_until("the goal reached", Duration::from_secs(60), |s| {
        status(s).contains("ARRIVED") && s.contains("arrived: the last waypoint")
    });
    tmux.keys(&["G"]);
    tmux.wait_until("the route again", LIMIT, |s| {
        status(s).contains("LOOP ROUTE") || status(s).contains("LOOP ARRIVED")
    });
    tmux.keys(&["Space"]);
    tmux.wait_until("E-STOP from the route", LIMIT, |s| {
        status(s).contains("E-STOP") && !status(s).contains("LOOP")
    });
    tmux.keys(&["q"]);
    let end = tmux.wait_for_within("EXIT=", LIMIT);
    assert!(end.contains("EXIT=0"), "{end}");
}

#[test]
fn on_the_simulator_the_loop_holds_a_heading_swims_to_a_goal_and_gives_way_to_the_operator() {
    // The dry-run floor is 2.46 x 1.38 m; the fish starts at (1.0, 0.69) heading along X.
    let _one = one_at_a_time();
    let dir = temp_dir("loop-live-sim");
    let rrd = dir.join("loop.rrd");
    let tmux = Tmux::start_sized(
        "loop-sim",
        &format!(
            "{BIN} sim --camera synthetic --goal 2.1,1.0 --camera-video-mbps 0 --record {}",
            rrd.display()
        ),
        160,
        45,
    );
    drive_the_loop(&tmux);
    // The recording, read back by Rerun's own decoder: the set heading while the loop
    // steered, whether it steered, the goal on the floor, and every mode change in the events.
    let data = RecordingData::read(&rrd).unwrap();
    let over_time = data.entities_over_time();
    for e in [
        entities::LOOP_SET_HEADING_DEG,
        entities::LOOP_STEERS,
        entities::LOOP_GOAL,
        entities::LOOP_ROUTE,
    ] {
        assert!(over_time.contains(&format!("/{e}")), "{e}: {over_time:?}");
    }
    let steers = data.scalars(&format!("/{}", entities::LOOP_STEERS), "time");
    assert!(steers.iter().any(|(_, v)| *v == 1.0) && steers.iter().any(|(_, v)| *v == 0.0));
    let events: Vec<String> = data
        .text_log(&format!("/{}", entities::EVENTS), "time")
        .into_iter()
        .map(|(_, t)| t)
        .collect();
    for change in [
        "loop: MANUAL -> HOLD",
        "-> MANUAL (the operator's key)",
        "loop: MANUAL -> ROUTE",
        "loop: ROUTE 1/1 -> ARRIVED",
    ] {
        assert!(
            events.iter().any(|e| e.contains(change)),
            "no '{change}' in {events:#?}"
        );
    }
    // The blueprint's heading series draws the set heading beside the measured one.
    let views = data.blueprint_views();
    assert!(
        views.iter().any(|v| v
            .name
            .starts_with("Found (1) or lost (0); the loop steering")),
        "{:?}",
        views.iter().map(|v| &v.name).collect::<Vec<_>>()
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn at_80_by_24_the_loop_s_mode_keeps_its_place_in_the_status_bar() {
    let _one = one_at_a_time();
    let tmux = Tmux::start_sized(
        "loop-small",
        &format!("{BIN} sim --camera synthetic --goal 2.1,1.0 --no-record"),
        80,
        24,
    );
    tmux.wait_until("the camera in the status bar", LIMIT, |s| {
        status(s).contains("cam ")
    });
    arm(&tmux);
    wait_until("the camera to find the fish", LIMIT, || {
        tmux.keys(&["H"]);
        std::thread::sleep(Duration::from_millis(300));
        status(&tmux.screen()).contains("HOLD")
    });
    let s = tmux.screen();
    assert!(status(&s).contains("ARMED"), "{s}");
    tmux.keys(&["Space"]);
    tmux.wait_until("E-STOP", LIMIT, |s| status(s).contains("E-STOP"));
    tmux.keys(&["q"]);
    tmux.wait_for("EXIT=0");
}

fn tank(name: &str, firmware: Option<&Path>) {
    let _one = one_at_a_time();
    let dir = temp_dir(name);
    let port = dir.join("board");
    let _board = board(&port, firmware);
    let tmux = Tmux::start_sized(
        name,
        &format!(
            "{BIN} tank --port {} --camera synthetic --goal 2.1,1.0 --no-record",
            port.display()
        ),
        160,
        45,
    );
    tmux.wait_for("link OK");
    drive_the_loop(&tmux);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn at_the_tank_on_the_emulator_the_loop_holds_swims_to_the_goal_and_e_stops() {
    tank("loop-tank-emulator", None);
}

#[cfg(feature = "firmware-sim")]
#[test]
fn at_the_tank_on_the_firmware_in_simavr_the_loop_holds_swims_to_the_goal_and_e_stops() {
    tank("loop-tank-firmware", Some(&common::boards::firmware_elf()));
}
