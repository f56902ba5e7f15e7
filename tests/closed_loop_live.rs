//! The closed loop in the live interface, the real binary in tmux, steered from the synthetic
//! camera's poses (docs/navigation.md): `sim --camera synthetic --goal X,Y`, and `tank
//! --camera synthetic --goal X,Y` against the Rust emulator and against the firmware in
//! simavr. `H` holds the measured heading, `G` swims to the goal; a steering key gives the
//! steering back; Space is E-STOP from each mode.

mod common;

use common::board_process::BoardProcess;
use common::rig_video::VideoTankSession;
use common::tmux::Tmux;
use common::{temp_dir, wait_until};
use robofish::recording::entities;
use robofish::recording::reader::RecordingData;
use std::path::Path;
use std::time::Duration;

const LIMIT: Duration = Duration::from_secs(40);

/// One session at a time: each session's camera and interface want a core of their own, and the
/// tests run beside others on a machine of two.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn one_at_a_time() -> std::sync::MutexGuard<'static, ()> {
    ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner())
}
const BIN: &str = env!("CARGO_BIN_EXE_robofish");

/// Quits a session that is not armed (or was E-STOPped), and checks it ended well.
fn quit(tmux: &Tmux) {
    tmux.keys(&["q"]);
    let end = tmux.wait_for_within("EXIT=", LIMIT);
    assert!(end.contains("EXIT=0"), "{end}");
}

/// The recording's event log, read back by Rerun's own decoder.
fn events_of(data: &RecordingData) -> Vec<String> {
    data.text_log(&format!("/{}", entities::EVENTS), "time")
        .into_iter()
        .map(|(_, t)| t)
        .collect()
}

/// Each of `said` is in some line of `events`.
fn assert_said(events: &[String], said: &[&str]) {
    for s in said {
        assert!(
            events.iter().any(|e| e.contains(s)),
            "no '{s}' in {events:#?}"
        );
    }
}

/// `entity` was logged over time in the recording.
fn assert_over_time(data: &RecordingData, entity: &str) {
    let over_time = data.entities_over_time();
    assert!(
        over_time.contains(&format!("/{entity}")),
        "no {entity} in {over_time:?}"
    );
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
    tmux.arm();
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
    assert!(common::tmux::armed(status(&s)), "{s}");
    // Held again, then Space: E-STOP, and the loop is the operator's.
    tmux.keys(&["H"]);
    tmux.wait_until("the hold again", LIMIT, |s| status(s).contains("LOOP HOLD"));
    tmux.keys(&["Space"]);
    let s = tmux.wait_until("E-STOP from the hold", LIMIT, |s| {
        status(s).contains("E-STOP") && !status(s).contains("LOOP")
    });
    assert!(s.contains("MANUAL"), "{s}");
    // Armed again: a typed heading held, then to the goal, then Space from the route.
    tmux.arm();
    tmux.keys(&["T"]);
    tmux.wait_for("Heading to hold, deg:");
    tmux.type_literal("45");
    tmux.keys(&["Enter"]);
    tmux.wait_until("the typed heading held", LIMIT, |s| {
        status(s).contains("LOOP HOLD 45 deg")
    });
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
    quit(tmux);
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
    let events = events_of(&data);
    assert_said(
        &events,
        &[
            "loop: MANUAL -> HOLD",
            "-> MANUAL (the operator's key)",
            "loop: MANUAL -> HOLD 45 deg",
            "loop: HOLD 45 deg -> ROUTE 1/1",
            "loop: ROUTE 1/1 -> ARRIVED",
        ],
    );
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
    tmux.arm();
    wait_until("the camera to find the fish", LIMIT, || {
        tmux.keys(&["H"]);
        std::thread::sleep(Duration::from_millis(300));
        status(&tmux.screen()).contains("HOLD")
    });
    let s = tmux.screen();
    assert!(common::tmux::armed(status(&s)), "{s}");
    tmux.keys(&["Space"]);
    tmux.wait_until("E-STOP", LIMIT, |s| status(s).contains("E-STOP"));
    tmux.keys(&["q"]);
    tmux.wait_for("EXIT=0");
}

#[test]
fn a_profile_hands_the_steering_to_the_loop_holds_then_swims_its_route() {
    let _one = one_at_a_time();
    let dir = temp_dir("loop-live-profile");
    let rrd = dir.join("profile.rrd");
    let profile = concat!(env!("CARGO_MANIFEST_DIR"), "/profiles/camera-route.toml");
    let tmux = Tmux::start_sized(
        "loop-profile",
        &format!(
            "{BIN} play {profile} --camera synthetic --camera-video-mbps 0 --record {}",
            rrd.display()
        ),
        160,
        45,
    );
    tmux.wait_for("closed loop: H holds the heading");
    // The profile's waypoints are on the floor's view before it plays.
    tmux.wait_until("the route on the floor", LIMIT, |s| {
        s.contains("measured, model, route")
    });
    // Arming starts the profile; at 1 s it holds 10 degrees, at 2.5 s it swims its route.
    tmux.arm();
    // The note reaches the event log through the control loop, a tick after the mode.
    tmux.wait_until("the profile's hold, told", LIMIT, |s| {
        status(s).contains("LOOP HOLD 10 deg") && s.contains("HOLD 10 deg (profile keyframe 1)")
    });
    tmux.wait_until("the profile's route", LIMIT, |s| {
        status(s).contains("LOOP ROUTE 1/2")
    });
    tmux.wait_until("the route swum", LIMIT, |s| {
        status(s).contains("LOOP ARRIVED") && s.contains("arrived: the last waypoint")
    });
    // Space: E-STOP, the profile ended.
    tmux.keys(&["Space"]);
    tmux.wait_until("E-STOP, the profile ended", LIMIT, |s| {
        status(s).contains("E-STOP") && !status(s).contains("profile '")
    });
    quit(&tmux);
    // The recording has the profile's route as the loop swam it, and the cues' notes.
    let data = RecordingData::read(&rrd).unwrap();
    assert_over_time(&data, entities::LOOP_ROUTE);
    let events = events_of(&data);
    assert_said(
        &events,
        &[
            "profile 'camera route' started",
            "loop: HOLD 10 deg (profile keyframe 1)",
            "(profile keyframe 2)",
            "loop: waypoint 1 reached; heading for waypoint 2",
        ],
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// The fence from a real tank file, live: a video of the rig's 1.54 x 0.86 m tank (decoded by
/// FFmpeg) filmed with the fish swimming along its middle. The fish is 0.74 m long and turns
/// on a circle about 1.1 m across: no turn fits in this tank, so once the loop steers, the
/// fence stops the tail and E-STOPs the board at once, and says so.
#[test]
fn in_a_tank_too_small_to_turn_in_the_fence_stops_the_tail_and_says_why() {
    let _one = one_at_a_time();
    let dir = temp_dir("loop-live-fence");
    let session = VideoTankSession::start(
        &dir,
        "loop-fence",
        "--fence-margin 0.1 --camera-video-mbps 0",
    );
    let (tmux, rrd) = (&session.tmux, &session.rrd);
    // In MANUAL the fence stands by: the operator steers and answers for the walls.
    tmux.arm();
    tmux.wait_until("the video's fish", LIMIT, |s| s.contains("measured   0."));
    std::thread::sleep(Duration::from_secs(1));
    assert!(common::tmux::armed(status(&tmux.screen())));
    tmux.keys(&["H"]);
    tmux.wait_until("the fence's stop, told", LIMIT, |s| {
        status(s).contains("LOOP FENCE STOP") && s.contains("no turn keeps the nose off the wall")
    });
    tmux.wait_until("the board's E-STOP", LIMIT, |s| {
        status(s).contains("E-STOP")
    });
    quit(tmux);
    // In the recording: the fence's margin on the floor, the stop and the mode change.
    let data = RecordingData::read(rrd).unwrap();
    assert_over_time(&data, entities::LOOP_FENCE);
    let events = events_of(&data);
    assert_said(&events, &["tail stopped, E-STOP", "-> FENCE STOP"]);
    let _ = std::fs::remove_dir_all(dir);
}

/// The number in the status bar between `before` and `after` (`cam 30 fps`, `t   12.34 s`).
fn status_number(screen: &str, before: &str, after: &str) -> Option<f64> {
    let bar = status(screen);
    let rest = &bar[bar.find(before)? + before.len()..];
    rest[..rest.find(after)?].trim().parse().ok()
}

/// The fewest frames a second the walled dry run's camera must give for its test: the loop
/// calls a fish lost after half a second without a pose (four frame intervals at 8 fps), and a
/// fence that sees the fish seldom cannot be judged.
const WALLED_MIN_FPS: f64 = 12.0;

/// A tank file of `length_m` x `width_m` with walls, in `dir`, for a dry run of it.
fn walled_tank(dir: &Path, length_m: f64, width_m: f64) -> std::path::PathBuf {
    let text = common::camera_rig::tank_text(true)
        .replace("length_m = 1.54", &format!("length_m = {length_m}"))
        .replace("width_m = 0.86", &format!("width_m = {width_m}"));
    let tank = dir.join("tank.toml");
    std::fs::write(&tank, text).unwrap();
    tank
}

/// `sim --camera synthetic --tank TANK FLAGS --record RRD` in tmux (160 x 45), armed, the fish
/// measured, and the camera's rate proven first: at least [`WALLED_MIN_FPS`] over the last
/// second, as the status bar shows it. Returns the session and the best rate seen.
fn walled_dry_run(name: &str, tank: &Path, flags: &str, rrd: &Path) -> (Tmux, f64) {
    walled_dry_run_in(name, "", tank, flags, rrd)
}

/// [`walled_dry_run`] with `env` (`NAME=value ...`) in the binary's environment.
fn walled_dry_run_in(name: &str, env: &str, tank: &Path, flags: &str, rrd: &Path) -> (Tmux, f64) {
    let tmux = Tmux::start_sized(
        name,
        &format!(
            "{env} {BIN} sim --camera synthetic --tank {} {flags} --camera-video-mbps 0 --record {}",
            tank.display(),
            rrd.display()
        ),
        160,
        45,
    );
    tmux.wait_for("closed loop: H holds the heading");
    tmux.arm();
    tmux.wait_until("the measured fish", LIMIT, |s| {
        s.contains("MEASURED (green)") && s.contains("measured   0.")
    });
    let mut best_fps = 0.0f64;
    tmux.wait_until(
        &format!("the camera at {WALLED_MIN_FPS} fps or more"),
        LIMIT,
        |s| {
            let fps = status_number(s, "cam ", " fps").unwrap_or(0.0);
            best_fps = best_fps.max(fps);
            fps >= WALLED_MIN_FPS
        },
    );
    (tmux, best_fps)
}

/// The fence on the simulator with the synthetic camera in the loop: the dry run films a 4 x 3
/// m tank's floor (from a tank file) with its walls, and the loop's hold is turned away from
/// them, for half a minute of the session's clock, the fish filmed and tracked all the while.
/// (In a 3 x 2 m tank a fish swimming along the middle has no turn that fits either way:
/// docs/navigation.md.)
#[test]
fn a_dry_run_in_a_walled_tank_keeps_the_filmed_fish_inside_the_fence() {
    let _one = one_at_a_time();
    let dir = temp_dir("loop-live-walls");
    let tank = walled_tank(&dir, 4.0, 3.0);
    let rrd = dir.join("walls.rrd");
    let (tmux, best_fps) = walled_dry_run("loop-walls", &tank, "", &rrd);
    assert!(
        tmux.screen()
            .contains("geofence 0.15 m inside the 4.00 x 3.00 m floor")
    );
    println!("the dry run's 3200 x 2400 camera reached {best_fps} frames a second before the hold");
    tmux.keys(&["H"]);
    let s = tmux.wait_until("the fence turning the hold away", LIMIT, |s| {
        status(s).contains("LOOP HOLD") && s.contains("geofence: turning")
    });
    // Half a minute of the session's own clock, watched frame by frame on the screen.
    let held_from_s = status_number(&s, "| t ", " s").expect("the session's clock");
    let s = tmux.wait_until("half a minute of the hold", Duration::from_secs(600), |s| {
        status(s).contains("FENCE STOP")
            || status_number(s, "| t ", " s").is_some_and(|t| t >= held_from_s + 30.0)
    });
    assert!(status(&s).contains("LOOP HOLD"), "{s}");
    tmux.keys(&["Space"]);
    tmux.wait_until("E-STOP", LIMIT, |s| status(s).contains("E-STOP"));
    quit(&tmux);
    // The measured head, frame by frame, never left the water inside the walls; the fish was
    // tracked in most frames, never lost for the loop's half second; the fence never had to
    // stop the tail.
    let data = RecordingData::read(&rrd).unwrap();
    let x = data.scalars(entities::MEASURED_X_M, "time");
    let y = data.scalars(entities::MEASURED_Y_M, "time");
    let heading = data.scalars(entities::MEASURED_HEADING_DEG, "time");
    let found = data.scalars(entities::MEASURED_FOUND, "time");
    assert!(x.len() == y.len() && x.len() == heading.len());
    // The recording's timeline is in nanoseconds of the session's clock.
    let in_hold = |t_ns: i64| {
        let t = t_ns as f64 * 1e-9;
        t >= held_from_s && t <= held_from_s + 30.0
    };
    let held: Vec<f64> = found
        .iter()
        .filter(|(t, _)| in_hold(*t))
        .map(|(_, v)| *v)
        .collect();
    let share = held.iter().sum::<f64>() / held.len().max(1) as f64;
    println!(
        "{} frames in the 30 s hold, the fish found in {:.1} % of them",
        held.len(),
        100.0 * share
    );
    assert!(
        held.len() as f64 >= 30.0 * WALLED_MIN_FPS * 0.5,
        "{} frames in 30 s",
        held.len()
    );
    assert!(
        share > 0.9,
        "the fish found in {:.1} % of frames",
        100.0 * share
    );
    let longest_gap_s = x
        .windows(2)
        .filter(|w| in_hold(w[0].0) && in_hold(w[1].0))
        .map(|w| (w[1].0 - w[0].0) as f64 * 1e-9)
        .fold(0.0, f64::max);
    assert!(
        longest_gap_s < 0.5,
        "no pose for {longest_gap_s:.2} s during the hold"
    );
    // The nose: half the head link ahead of its centre.
    let ahead_m = 0.5 * robofish::config::FishFile::prototype().fish.links[0].length_m;
    let inside_m = x
        .iter()
        .zip(&y)
        .zip(&heading)
        .map(|(((_, x), (_, y)), (_, h))| {
            let (s, c) = h.to_radians().sin_cos();
            let (nx, ny) = (x + ahead_m * c, y + ahead_m * s);
            nx.min(4.0 - nx).min(ny).min(3.0 - ny)
        })
        .fold(f64::MAX, f64::min);
    println!("the nose came within {inside_m:.3} m of a wall (the margin is 0.15 m)");
    assert!(inside_m > 0.0, "the nose reached a wall: {inside_m:.3} m");
    let events = events_of(&data);
    assert!(
        !events
            .iter()
            .any(|e| e.contains("FENCE STOP") || e.contains("tracking lost")),
        "{events:#?}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

fn tank(name: &str, firmware: Option<&Path>) {
    let _one = one_at_a_time();
    let dir = temp_dir(name);
    let port = dir.join("board");
    let _board = BoardProcess::start(&port, firmware);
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

/// Presses H and G in turn `times` times, each engagement given back by a steering key after
/// a second of the session's clock; then Space and quit. Returns the recording and how many
/// engagements it holds (at least `times`).
fn engage_in_turn_then_stop(tmux: &Tmux, rrd: &Path, times: usize) -> (RecordingData, usize) {
    for k in 0..times {
        let (key, mode) = if k % 2 == 0 {
            ("H", "LOOP HOLD")
        } else {
            ("G", "LOOP ")
        };
        tmux.keys(&[key]);
        let s = tmux.wait_until(&format!("engagement {} ({key})", k + 1), LIMIT, |s| {
            status(s).contains(mode)
        });
        let from_s = status_number(&s, "| t ", " s").expect("the session's clock");
        tmux.wait_until("a second of the loop", LIMIT, |s| {
            status_number(s, "| t ", " s").is_some_and(|t| t >= from_s + 1.0)
        });
        tmux.keys(&["Left"]);
        tmux.wait_until("the operator taking over", LIMIT, |s| {
            !status(s).contains("LOOP")
        });
    }
    tmux.keys(&["Space"]);
    tmux.wait_until("E-STOP", LIMIT, |s| status(s).contains("E-STOP"));
    quit(tmux);
    let data = RecordingData::read(rrd).unwrap();
    let events = events_of(&data);
    let engaged = events
        .iter()
        .filter(|e| e.contains("loop: MANUAL -> "))
        .count();
    assert!(engaged >= times, "{engaged} engagements in {events:#?}");
    (data, engaged)
}

/// Engaging the loop beside other work: in a walled 4 x 3 m tank on the simulator, with both
/// cores kept busy by other processes (as a second build would), H and G are pressed twenty
/// times in turn, each engagement given back by a steering key after a second of the session's
/// clock. The fence's escapes are swum off the interface's thread, so no engagement leaves the
/// camera without frames: the loop never calls the fish lost while its poses keep coming.
#[test]
#[cfg_attr(
    not(feature = "firmware-sim"),
    ignore = "minutes of live sessions: run with the README's test command (--features firmware-sim)"
)]
fn engaging_the_loop_twenty_times_on_a_busy_machine_never_loses_the_fish() {
    let _one = one_at_a_time();
    let dir = temp_dir("loop-live-engage");
    let tank = walled_tank(&dir, 4.0, 3.0);
    let rrd = dir.join("engage.rrd");
    let _load = common::cpu_load::CpuLoad::start(2);
    // The rate first, on this busy machine.
    let (tmux, best_fps) = walled_dry_run("loop-engage", &tank, "--goal 2.0,1.5", &rrd);
    println!("the busy machine's dry-run camera reached {best_fps} frames a second");
    let (data, engaged) = engage_in_turn_then_stop(&tmux, &rrd, 20);
    // A loss is right only where the poses had stopped for the loop's half second: each one
    // declared is checked against the measured frames before it (the recording's timeline is
    // in nanoseconds of the session's clock).
    let frames_ns: Vec<i64> = data
        .scalars(entities::MEASURED_X_M, "time")
        .iter()
        .map(|(t, _)| *t)
        .collect();
    let gap_before_s = |t_ns: i64| {
        let last = frames_ns.partition_point(|f| *f <= t_ns);
        last.checked_sub(1)
            .map_or(f64::INFINITY, |k| (t_ns - frames_ns[k]) as f64 * 1e-9)
    };
    let log = data.text_log(&format!("/{}", entities::EVENTS), "time");
    let lost: Vec<(f64, f64)> = log
        .iter()
        .filter(|(_, e)| e.contains("tracking lost"))
        .map(|(t, _)| (*t as f64 * 1e-9, gap_before_s(*t)))
        .collect();
    println!(
        "{engaged} engagements, {} frames; tracking lost {} times (at, s; no pose for, s): \
         {lost:?}",
        frames_ns.len(),
        lost.len()
    );
    assert!(
        lost.iter().all(|(_, gap_s)| *gap_s >= 0.45),
        "tracking lost while poses were arriving (at, s; no pose for, s): {lost:?}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// The interface's thread held up for 0.8 s after every key (longer than the loop's half
/// second to call the fish lost), as a busy machine can hold it: the control loop and the camera
/// go on without it, the camera filming the fish as the loop has it and stamping it with the
/// loop's clock, and the interface, catching up on the queued ticks, takes the queued frames
/// before judging them. No engagement loses the fish.
#[test]
#[cfg_attr(
    not(all(feature = "firmware-sim", feature = "test-hooks")),
    ignore = "a live session through a test hook: run with the README's test command \
              (--features firmware-sim,test-hooks)"
)]
fn an_interface_held_up_after_every_key_never_loses_the_fish_the_camera_kept_filming() {
    let _one = one_at_a_time();
    let dir = temp_dir("loop-live-held-up");
    let tank = walled_tank(&dir, 4.0, 3.0);
    let rrd = dir.join("held-up.rrd");
    let env = format!("{}=hold-up", robofish::tui::runtime::FAULT_ENV);
    let (tmux, best_fps) = walled_dry_run_in("loop-held-up", &env, &tank, "--goal 2.0,1.5", &rrd);
    println!("the dry-run camera reached {best_fps} frames a second");
    let (data, engaged) = engage_in_turn_then_stop(&tmux, &rrd, 6);
    let events = events_of(&data);
    let lost: Vec<&String> = events
        .iter()
        .filter(|e| e.contains("tracking lost"))
        .collect();
    // The frames' stamps run on through every hold-up, from the first engagement on: the
    // camera's clock is the loop's.
    let log = data.text_log(&format!("/{}", entities::EVENTS), "time");
    let first_engaged_s = log
        .iter()
        .find(|(_, e)| e.contains("loop: MANUAL -> "))
        .map(|(t, _)| *t as f64 * 1e-9)
        .expect("an engagement in the recording");
    let frames: Vec<(f64, f64)> = data
        .scalars(entities::MEASURED_FOUND, "time")
        .iter()
        .map(|(t, found)| (*t as f64 * 1e-9, *found))
        .filter(|(t, _)| *t >= first_engaged_s)
        .collect();
    let frames_s: Vec<f64> = frames.iter().map(|(t, _)| *t).collect();
    let found = frames.iter().filter(|(_, f)| *f > 0.5).count();
    let lost_frames_s: Vec<String> = frames
        .iter()
        .filter(|(_, f)| *f < 0.5)
        .map(|(t, _)| format!("{t:.2}"))
        .collect();
    println!("frames without the fish at (s): {lost_frames_s:?}");
    let (widest_at_s, widest_gap_s) = frames_s
        .windows(2)
        .map(|w| (w[0], w[1] - w[0]))
        .fold((0.0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
    println!(
        "{engaged} engagements held up 0.8 s each, {} frames ({found} found) from {:.2} to {:.2} \
         s, the widest gap between their stamps {widest_gap_s:.3} s after {widest_at_s:.2} s; \
         tracking lost {} times",
        frames_s.len(),
        frames_s.first().unwrap_or(&0.0),
        frames_s.last().unwrap_or(&0.0),
        lost.len()
    );
    // A frame whose fish is lost is searched for over the whole picture, which can take half
    // a second of this 3200 x 2400 floor; a stamp standing still for a hold-up is 0.8 s.
    assert!(
        widest_gap_s < 0.7,
        "the camera's stamps stood still for {widest_gap_s:.3} s while the interface was held up"
    );
    assert!(lost.is_empty(), "the fish was called lost: {lost:#?}");
    let _ = std::fs::remove_dir_all(dir);
}

/// Ten random starts and goals in a walled 4 x 3 m tank, live: the dry run's fish placed at
/// each start (`--start X,Y,DEG`, any heading), `G` pressed once the camera keeps its rate,
/// and the route watched to its end on the screen. Every goal is reached or given up with its
/// message within the loop's minute; the measured nose never crosses a wall, and the margin
/// only where the fence has said so.
#[test]
#[cfg_attr(
    not(feature = "firmware-sim"),
    ignore = "minutes of live sessions: run with the README's test command (--features firmware-sim)"
)]
fn ten_random_starts_and_goals_live_in_a_walled_tank_keep_the_nose_off_the_walls() {
    use rand::{Rng, SeedableRng};
    let _one = one_at_a_time();
    let dir = temp_dir("loop-live-random");
    let tank = walled_tank(&dir, 4.0, 3.0);
    let ahead_m = 0.5 * robofish::config::FishFile::prototype().fish.links[0].length_m;
    let mut rng = rand::rngs::StdRng::seed_from_u64(10);
    let (mut reached, mut closest_m) = (0, f64::INFINITY);
    for k in 0..10 {
        let start = (rng.random_range(0.9..3.1), rng.random_range(0.9..2.1));
        let heading_deg: f64 = rng.random_range(-180.0..180.0);
        let goal = (rng.random_range(0.3..3.7), rng.random_range(0.3..2.7));
        let rrd = dir.join(format!("run{k}.rrd"));
        let what = format!(
            "run {k} from ({:.2}, {:.2}) heading {heading_deg:.0} deg to ({:.2}, {:.2})",
            start.0, start.1, goal.0, goal.1
        );
        let flags = format!(
            "--start {:.3},{:.3},{heading_deg:.1} --goal {:.3},{:.3}",
            start.0, start.1, goal.0, goal.1
        );
        let (tmux, _) = walled_dry_run(&format!("loop-random-{k}"), &tank, &flags, &rrd);
        tmux.keys(&["G"]);
        let s = tmux.wait_until("the route on screen", LIMIT, |s| {
            status(s).contains("LOOP ")
        });
        let engaged_s = status_number(&s, "| t ", " s").expect("the session's clock");
        // The route's end, within the loop's minute of the session's clock.
        let s = tmux.wait_until(
            &format!("{what}: the route's end"),
            Duration::from_secs(600),
            |s| {
                ["ARRIVED", "GAVE UP", "FENCE STOP"]
                    .iter()
                    .any(|m| status(s).contains(m))
                    || status_number(s, "| t ", " s").is_some_and(|t| t > engaged_s + 62.0)
            },
        );
        let ended = status(&s).to_string();
        tmux.keys(&["Space"]);
        tmux.wait_until("E-STOP", LIMIT, |s| status(s).contains("E-STOP"));
        quit(&tmux);
        assert!(
            ended.contains("ARRIVED") || ended.contains("GAVE UP"),
            "{what}: the route ended {ended}"
        );
        let data = RecordingData::read(&rrd).unwrap();
        let events = events_of(&data);
        if ended.contains("GAVE UP") {
            assert_said(&events, &["gave up:"]);
        } else {
            reached += 1;
        }
        let x = data.scalars(entities::MEASURED_X_M, "time");
        let y = data.scalars(entities::MEASURED_Y_M, "time");
        let heading = data.scalars(entities::MEASURED_HEADING_DEG, "time");
        // The fish was measured where it was asked to start.
        let (x0, y0, h0) = (x[0].1, y[0].1, heading[0].1);
        assert!(
            (x0 - start.0).hypot(y0 - start.1) < 0.05
                && robofish::model::angle::wrap_angle((h0 - heading_deg).to_radians()).abs()
                    < 5f64.to_radians(),
            "{what}: first measured at ({x0:.3}, {y0:.3}) heading {h0:.1}"
        );
        let fence_said = events.iter().any(|e| e.starts_with("geofence:"));
        for (((_, x), (_, y)), (_, h)) in x.iter().zip(&y).zip(&heading) {
            let (s, c) = h.to_radians().sin_cos();
            let (nx, ny) = (x + ahead_m * c, y + ahead_m * s);
            let wall = nx.min(4.0 - nx).min(ny).min(3.0 - ny);
            closest_m = closest_m.min(wall);
            assert!(
                wall > 0.0,
                "{what}: the nose at ({nx:.3}, {ny:.3}), in a wall"
            );
            assert!(
                wall >= 0.15 || fence_said,
                "{what}: past the margin at ({nx:.3}, {ny:.3}), the fence silent"
            );
        }
        println!("{what}: {ended}");
    }
    println!(
        "10 live runs: {reached} reached, the measured nose at least {:.0} mm from a wall",
        1e3 * closest_m
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// The hold at and across 180 degrees, live: in the dry run of a walled 5.1 x 3.8 m tank, the
/// fish started near one end heading 170 or 150 degrees (`--start`, its tail inside the fence),
/// and `T` set to 180, -150 (a 60 degree turn through the wrap) and 179: the measured heading,
/// averaged over each tail beat, stays within 2 degrees RMS of the set one from 4 s after the
/// hold (6 s after the 60 degree turn) to the fence's first word (or 14 s).
#[test]
#[cfg_attr(
    not(feature = "firmware-sim"),
    ignore = "minutes of live sessions: run with the README's test command (--features firmware-sim)"
)]
fn live_the_hold_keeps_headings_at_and_across_180_degrees_within_two_degrees() {
    let _one = one_at_a_time();
    let dir = temp_dir("loop-live-180");
    let tank = walled_tank(&dir, 5.1, 3.8);
    let beat_s = 1.0
        / robofish::config::FishFile::prototype()
            .fish
            .default_gait
            .frequency_hz;
    let wrap = |d: f64| (d + 180.0).rem_euclid(360.0) - 180.0;
    for (k, (start, set_deg, settle_s)) in [
        ("4.3,1.9,170", 180.0, 4.0),
        ("4.3,3.0,150", -150.0, 6.0),
        ("4.3,1.9,170", 179.0, 4.0),
    ]
    .into_iter()
    .enumerate()
    {
        let rrd = dir.join(format!("hold{k}.rrd"));
        let flags = format!("--start {start}");
        let (tmux, _) = walled_dry_run(&format!("loop-180-{k}"), &tank, &flags, &rrd);
        tmux.keys(&["T"]);
        tmux.wait_for("Heading to hold, deg:");
        tmux.type_literal(&format!("{set_deg}"));
        tmux.keys(&["Enter"]);
        let s = tmux.wait_until(&format!("the hold of {set_deg} deg"), LIMIT, |s| {
            status(s).contains("LOOP HOLD")
        });
        let from_s = status_number(&s, "| t ", " s").expect("the session's clock");
        tmux.wait_until(
            &format!("14 s of {set_deg} deg"),
            Duration::from_secs(600),
            |s| status_number(s, "| t ", " s").is_some_and(|t| t >= from_s + 14.0),
        );
        tmux.keys(&["Space"]);
        tmux.wait_until("E-STOP", LIMIT, |s| status(s).contains("E-STOP"));
        quit(&tmux);
        let data = RecordingData::read(&rrd).unwrap();
        let heading = data.scalars(entities::MEASURED_HEADING_DEG, "time");
        let fenced_s = data
            .text_log(&format!("/{}", entities::EVENTS), "time")
            .iter()
            .find(|(_, e)| e.contains("geofence: turning"))
            .map_or(f64::INFINITY, |(t, _)| *t as f64 * 1e-9);
        let to_s = (from_s + 14.0).min(fenced_s);
        // Beat by beat, the mean error on the circle.
        let (mut t, mut errors) = (from_s + settle_s, Vec::new());
        while t + beat_s <= to_s {
            let beat: Vec<f64> = heading
                .iter()
                .filter(|(ns, _)| {
                    let s = *ns as f64 * 1e-9;
                    s >= t && s < t + beat_s
                })
                .map(|(_, h)| wrap(h - set_deg))
                .collect();
            if !beat.is_empty() {
                errors.push(beat.iter().sum::<f64>() / beat.len() as f64);
            }
            t += beat_s;
        }
        let rms = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len().max(1) as f64).sqrt();
        println!(
            "live hold of {set_deg} deg from {start}: {rms:.2} deg RMS over {} beats (to {:.1} s \
             of the hold)",
            errors.len(),
            to_s - from_s
        );
        assert!(errors.len() >= 5, "{} beats measured", errors.len());
        let events: Vec<String> = data
            .text_log(&format!("/{}", entities::EVENTS), "time")
            .iter()
            .map(|(t, e)| format!("{:.2} s {e}", *t as f64 * 1e-9))
            .collect();
        assert!(
            rms < 2.0,
            "the hold of {set_deg} deg: {rms:.2} deg RMS; beat errors {errors:.2?}; events {events:#?}"
        );
    }
    let _ = std::fs::remove_dir_all(dir);
}
