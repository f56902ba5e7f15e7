//! The loop closed through the synthetic camera (30 fps, 1 mm and 0.3 degrees of noise, two
//! frames of latency, 5 % of frames lost) on the simulated prototype: heading hold, a goal, a
//! square of waypoints, the geofence from random starts, and the tracking cut mid-run
//! (docs/navigation.md). The guidance sees only the camera's poses.

use rand::{Rng, SeedableRng};
use robofish::control::geofence::{FishNow, Geofence};
use robofish::model::angle::wrap_angle;
use robofish::model::{Fish, HydroModel, ServoModel, SwimSettings, Vec2};
use robofish::sim::closed_loop::{ClosedLoopSpec, LoopOutcome, Task, run};
use robofish::sim::manoeuvre::ManoeuvreTable;
use robofish::sim::pose_camera::PoseCameraSpec;

fn spec(task: Task, duration_s: f64) -> ClosedLoopSpec {
    let fish = Fish::prototype();
    ClosedLoopSpec {
        settings: SwimSettings::defaults(&fish),
        fish,
        hydro: HydroModel::Lighthill,
        servo: ServoModel::Torque,
        duration_s,
        start_head_m: Vec2::zeros(),
        start_heading_rad: 0.0,
        camera: PoseCameraSpec::default(),
        fence: None,
        task,
        engage_s: 2.0,
        resume_at_s: None,
    }
}

/// Whether the fence finds a way out for `base`'s fish at rest at `head`, heading `heading`.
fn way_out_at_rest(
    fence: &Geofence,
    base: &ClosedLoopSpec,
    table: &robofish::control::geofence::EscapeTable,
    head: Vec2,
    heading: f64,
) -> bool {
    let at_rest = FishNow {
        head_m: head,
        heading_rad: heading,
        speed_m_s: 0.0,
        bias_rad: 0.0,
        turning_rad: 0.0,
        nose_ahead_m: 0.5 * base.fish.links[0].length_m,
    };
    fence.way_out_m(&at_rest, table, base.fish.steering.fence_bias_rad) >= 0.0
}

/// The fence's escape table for `base`'s fish and gait.
fn escapes_of(base: &ClosedLoopSpec) -> robofish::control::geofence::EscapeTable {
    ManoeuvreTable::swim(
        &base.fish,
        &base.settings,
        base.hydro,
        base.servo,
        base.fish.steering.fence_bias_rad,
    )
    .unwrap()
    .escapes
}

/// A run's events and every `every`th sample of its path, for looking into one run.
fn print_run(o: &LoopOutcome, every: usize) {
    for e in &o.events {
        println!("  {:.2} s: {}", e.0, e.1);
    }
    for x in o.samples.iter().step_by(every) {
        println!(
            "  {:.2} nose ({:.3}, {:.3}) hdg {:.0} bias {:.0} amp {:.2} v {:.3} {}",
            x.time_s,
            x.nose_m.x,
            x.nose_m.y,
            x.heading_rad.to_degrees(),
            x.bias_command_rad.to_degrees(),
            x.amplitude_scale,
            x.speed_m_s,
            x.mode
        );
    }
}

fn body_length_m() -> f64 {
    Fish::prototype().body_length_m()
}

/// The heading averaged over each beat, against the set heading, RMS over `[from, to]` (s).
fn heading_rms_deg(o: &LoopOutcome, set: f64, from: f64, to: f64, beat_s: f64) -> f64 {
    let mut errors = Vec::new();
    let mut t = from;
    while t + beat_s <= to {
        let beat: Vec<f64> = o
            .samples
            .iter()
            .filter(|s| s.time_s >= t && s.time_s < t + beat_s)
            .map(|s| wrap_angle(s.heading_rad - set))
            .collect();
        errors.push(beat.iter().sum::<f64>() / beat.len().max(1) as f64);
        t += beat_s;
    }
    (errors.iter().map(|e| e * e).sum::<f64>() / errors.len().max(1) as f64)
        .sqrt()
        .to_degrees()
}

#[test]
fn heading_hold_keeps_the_set_heading_within_two_degrees_over_a_minute() {
    // Set 40 degrees off the fish's own heading: the hold turns it there first.
    let set = 40f64.to_radians();
    let o = run(&spec(Task::HoldHeading(Some(set)), 92.0)).unwrap();
    let beat = 1.0 / SwimSettings::defaults(&Fish::prototype()).frequency_hz;
    let rms = heading_rms_deg(&o, set, 32.0, 92.0, beat);
    println!(
        "heading hold: {rms:.2} deg RMS over 60 s (beat-averaged), events {:?}",
        o.events
    );
    assert!(rms < 2.0, "{rms:.2} deg RMS");
    assert!(o.final_mode.starts_with("HOLD"), "{}", o.final_mode);
}

#[test]
fn the_hold_keeps_headings_at_and_across_180_degrees_within_two_degrees() {
    // The camera's headings are wrapped at +-180 degrees; the loop's filter averages them on
    // the circle. Each set heading from a start 10 to 60 degrees off it, the last through the
    // wrap (150 to -150 degrees is a 60 degree turn through 180).
    let beat = 1.0 / SwimSettings::defaults(&Fish::prototype()).frequency_hz;
    for (start_deg, set_deg) in [
        (170.0, 180.0),
        (170.0, 179.0),
        (-170.0, -179.0),
        (150.0, -150.0),
    ] {
        let set = f64::to_radians(set_deg);
        let mut s = spec(Task::HoldHeading(Some(set)), 62.0);
        s.start_heading_rad = f64::to_radians(start_deg);
        let o = run(&s).unwrap();
        let rms = heading_rms_deg(&o, set, 32.0, 62.0, beat);
        println!("hold {set_deg} deg from {start_deg}: {rms:.2} deg RMS over 30 s");
        assert!(
            rms < 2.0,
            "hold {set_deg} from {start_deg}: {rms:.2} deg RMS"
        );
    }
}

#[test]
fn a_goal_three_metres_away_is_reached_within_half_a_body_length() {
    let goal = [2.1, 2.1];
    let o = run(&spec(Task::Route(vec![goal]), 120.0)).unwrap();
    let arrived = o.arrived_s.expect("arrived");
    let at = o
        .samples
        .iter()
        .find(|s| s.time_s >= arrived)
        .unwrap()
        .head_m;
    let miss = (at - Vec2::new(goal[0], goal[1])).norm();
    println!("goal 3 m away: reached after {arrived:.1} s, {miss:.3} m from it");
    assert!(miss <= 0.5 * body_length_m() + 0.05, "{miss} m");
    // Arrived, the tail stops and the steering is centred: the fish glides to a stop instead
    // of circling on the last steering it had (on this fish's low tangential drag, a glide of
    // metres: the fence keeps it off the walls meanwhile).
    let after: Vec<_> = o
        .samples
        .iter()
        .filter(|s| s.time_s >= arrived + 0.1)
        .collect();
    assert!(
        after
            .iter()
            .all(|s| s.amplitude_scale == 0.0 && s.bias_command_rad == 0.0)
    );
    let last = after.last().unwrap();
    let drift = (last.head_m - Vec2::new(goal[0], goal[1])).norm();
    println!(
        "  then {:.1} s later: {:.3} m/s, {drift:.2} m from the goal",
        last.time_s - arrived,
        last.speed_m_s
    );
    assert!(
        last.speed_m_s < 0.02,
        "still swimming at {} m/s",
        last.speed_m_s
    );
}

#[test]
fn a_square_of_four_waypoints_is_flown_in_order() {
    let square = vec![[2.0, 0.0], [2.0, 2.0], [0.0, 2.0], [0.0, 0.0]];
    let o = run(&spec(Task::Route(square.clone()), 240.0)).unwrap();
    let arrived = o.arrived_s.expect("the square's last waypoint");
    // Each corner passed within the arrival radius, in order.
    let mut t = 0.0;
    for (k, w) in square.iter().enumerate() {
        let w = Vec2::new(w[0], w[1]);
        let pass = o
            .samples
            .iter()
            .filter(|s| s.time_s >= t)
            .find(|s| (s.head_m - w).norm() < 0.5 * body_length_m() + 0.02)
            .unwrap_or_else(|| panic!("waypoint {} never reached after {t:.1} s", k + 1));
        t = pass.time_s;
    }
    println!("square: flown in {arrived:.1} s");
}

#[test]
fn from_a_hundred_random_starts_the_fish_never_crosses_the_fence_margin() {
    // A 3 x 2 m tank, the margin 0.15 m; starts anywhere inside the margin with room for the
    // body, any heading, the fish at rest and the loop holding that heading (so that only the
    // fence turns it). A start from which, by the model, no turn keeps the nose inside (at
    // rest, heading at a wall it cannot turn short of) is drawn again: no steering saves it,
    // and the fence says so before the tail starts. How many were drawn again is printed.
    let (w, l, margin) = (3.0, 2.0, 0.15);
    let fence = Geofence::of_floor((w, l), margin);
    let base = spec(Task::HoldHeading(None), 40.0);
    let table = escapes_of(&base);
    // FENCE_SEED draws another hundred.
    let seed = std::env::var("FENCE_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(25);
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let mut crossings = Vec::new();
    let mut stops = 0;
    let mut redrawn = 0;
    let mut closest = f64::INFINITY;
    let bl = body_length_m();
    for k in 0..100 {
        let (head, heading) = loop {
            let head = Vec2::new(
                rng.random_range(margin + 0.5 * bl..w - margin - 0.5 * bl),
                rng.random_range(margin + 0.5 * bl..l - margin - 0.5 * bl),
            );
            let heading = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
            if way_out_at_rest(&fence, &base, &table, head, heading) {
                break (head, heading);
            }
            redrawn += 1;
        };
        let mut s = spec(Task::HoldHeading(Some(heading)), 40.0);
        s.start_head_m = head;
        s.start_heading_rad = heading;
        s.fence = Some(fence);
        s.engage_s = 0.0;
        s.camera.seed = 100 + k;
        let o = run(&s).unwrap();
        if std::env::var("FENCE_START")
            .ok()
            .and_then(|v| v.parse::<u64>().ok())
            == Some(k)
        {
            println!(
                "start {k}: ({:.2}, {:.2}) heading {:.0} deg",
                head.x,
                head.y,
                heading.to_degrees()
            );
            print_run(&o, 10);
        }
        stops += usize::from(o.fence_stop_s.is_some());
        for x in &o.samples {
            closest = closest.min(fence.nearest_wall(x.nose_m).1);
        }
        if let Some(bad) = o.samples.iter().find(|x| !fence.inside(x.nose_m)) {
            crossings.push(format!(
                "start {k} at ({:.2}, {:.2}) heading {:.0} deg: the nose at ({:.3}, {:.3}) at {:.1} s",
                head.x,
                head.y,
                heading.to_degrees(),
                bad.nose_m.x,
                bad.nose_m.y,
                bad.time_s
            ));
        }
    }
    println!(
        "100 random starts: {} crossings, {stops} fence stops; {redrawn} starts drawn again \
         (no way out from rest); the nose came within {:.1} mm of the margin",
        crossings.len(),
        closest * 1e3
    );
    assert!(
        redrawn < 100,
        "{redrawn} starts had no way out, against 100 with one"
    );
    assert!(crossings.is_empty(), "{crossings:#?}");
}

#[test]
fn tracking_cut_for_two_seconds_slows_the_fish_straight_and_waits_to_be_asked() {
    let set = 0.0;
    let mut s = spec(Task::HoldHeading(Some(set)), 40.0);
    s.camera.cut_s = Some((20.0, 22.0));
    let o = run(&s).unwrap();
    let lost = o
        .events
        .iter()
        .find(|(_, e)| e.starts_with("tracking lost"))
        .expect("the loss is told");
    assert!(lost.0 > 20.4 && lost.0 < 20.7 + 0.1, "{lost:?}");
    // Steering centred and amplitude falling from the loss on; still lost at the end (no one
    // asked), the tail still by then.
    let after: Vec<_> = o
        .samples
        .iter()
        .filter(|x| x.time_s > lost.0 + 0.05)
        .collect();
    assert!(after.iter().all(|x| x.bias_command_rad == 0.0));
    assert!(
        after.iter().all(|x| x.mode == "TRACKING LOST"),
        "{:?}",
        o.final_mode
    );
    assert!(after.last().unwrap().amplitude_scale == 0.0);
    // The fish slows (it glides on: this fish coasts metres): over the last 5 s its head moves
    // less than 30 % of what it swam in the 5 s before the cut; and straight, its heading
    // within 10 degrees of where it was held.
    let moved = |from: f64, to: f64| {
        let at = |t: f64| o.samples.iter().find(|x| x.time_s >= t).unwrap().head_m;
        (at(to) - at(from)).norm()
    };
    let (before, late) = (moved(15.0, 20.0), moved(35.0, 40.0));
    println!("cut: {before:.2} m in the 5 s before it, {late:.2} m in the last 5 s");
    assert!(late < 0.3 * before, "{late} m against {before} m");
    for x in &after {
        assert!(
            wrap_angle(x.heading_rad - set).abs() < 10f64.to_radians(),
            "heading {:.1} deg at {:.1} s",
            x.heading_rad.to_degrees(),
            x.time_s
        );
    }
    let speed_before = o
        .samples
        .iter()
        .find(|x| x.time_s >= 19.0)
        .unwrap()
        .speed_m_s;
    println!(
        "cut: lost at {:.2} s; speed {:.3} m/s before, final mode {}",
        lost.0, speed_before, o.final_mode
    );
    // Asked back at 25 s, after the tracking came back: it holds again.
    let mut s = s.clone();
    s.resume_at_s = Some(25.0);
    let o = run(&s).unwrap();
    assert!(o.final_mode.starts_with("HOLD"), "{}", o.final_mode);
}

#[test]
fn the_fish_turns_tighter_with_more_bias_and_glides_further_from_more_speed() {
    let s = spec(Task::HoldHeading(None), 1.0);
    let radius = |deg: f64| {
        ManoeuvreTable::swim(&s.fish, &s.settings, s.hydro, s.servo, deg.to_radians()).unwrap()
    };
    let (t20, t35) = (radius(20.0), radius(35.0));
    let bl = body_length_m();
    println!(
        "turn radius {:.3} m at 20 deg, {:.3} m at 35 deg; cruise {:.3} m/s; glide {:.2} m from \
         0.1 m/s, {:.2} m from the cruise",
        t20.turn_radius_m,
        t35.turn_radius_m,
        t20.cruise_m_s,
        t20.stopping_m(0.1),
        t20.stopping_m(t20.cruise_m_s)
    );
    // The escapes: positive bias turns the fish left, so every escape's circle lies to the
    // left of the head (the fence mirrors them for the right), a little over the steady
    // radius away, with the nose's path within a body length of its centre.
    for row in &t35.escapes.rows {
        for (speed, e) in &row.by_speed {
            assert!(
                e.centre_aside_m > 0.3
                    && e.centre_aside_m < 0.8
                    && e.reach_m > 0.3
                    && e.reach_m < bl,
                "from bias {:.2} rad at {speed:.2} m/s: {e:?}",
                row.bias_rad
            );
        }
    }
    assert!(t35.turn_radius_m < 0.7 * t20.turn_radius_m);
    assert!(t20.turn_radius_m > 0.3 && t20.turn_radius_m < 3.0);
    assert!(t20.stopping_m(0.1) > 0.0);
    assert!(t20.stopping_m(0.3) > t20.stopping_m(0.1));
    assert!(t20.stopping_m(0.01) == 0.0);
}

#[test]
fn a_goal_inside_the_fishs_tightest_turn_is_come_at_from_outside_and_reached() {
    // The prototype's tightest turn is about 0.55 m across its radius: goals 0.6 to 1 m to the
    // side of the start, or behind it, lie inside it; steered at straight, the fish circles them.
    for goal in [
        [0.0, 1.0],
        [0.0, -1.0],
        [0.215, -0.992],
        [-0.5, 0.8],
        [0.3, 0.6],
    ] {
        let o = run(&spec(Task::Route(vec![goal]), 62.0)).unwrap();
        let said: Vec<&str> = o.events.iter().map(|(_, e)| e.as_str()).collect();
        println!(
            "goal {goal:?}: arrived {:?}, gave up {:?}, {said:#?}",
            o.arrived_s, o.gave_up_s
        );
        let arrived = o
            .arrived_s
            .unwrap_or_else(|| panic!("goal {goal:?} not reached: {said:#?}"));
        assert!(
            arrived < 2.0 + 40.0,
            "goal {goal:?} reached only after {arrived:.1} s"
        );
    }
}

#[test]
fn a_goal_the_fish_cannot_reach_is_given_up_after_a_minute_saying_so() {
    // A goal 0.2 m ahead of a fish whose steering cannot turn it (no bias at all): it swims
    // past and away, never within half a body length again.
    let mut s = spec(Task::Route(vec![[-3.0, 0.0]]), 70.0);
    s.fish.steering.max_bias_rad = 1e-6;
    s.fish.steering.fence_bias_rad = 1e-6;
    let o = run(&s).unwrap();
    let gave_up = o.gave_up_s.expect("given up");
    assert!(
        (61.9..62.5).contains(&gave_up),
        "given up at {gave_up:.2} s"
    );
    assert!(o.final_mode.starts_with("GAVE UP"), "{}", o.final_mode);
    assert!(
        o.events
            .iter()
            .any(|(_, e)| e.starts_with("gave up: waypoint 1 (-3.00, 0.00) m not reached in 60 s")),
        "{:#?}",
        o.events
    );
    // Given up, the tail stops and the steering is centred.
    assert!(
        o.samples
            .iter()
            .filter(|x| x.time_s > gave_up + 0.1)
            .all(|x| x.amplitude_scale == 0.0 && x.bias_command_rad == 0.0)
    );
}

#[test]
fn headless_navigation_in_a_tank_keeps_the_nose_off_the_walls_from_forty_random_starts() {
    use robofish::control::geofence::Geofence;
    use robofish::sim::run::{InTank, RunSpec, run as run_headless};
    // A 4 x 3 m tank, a fence 0.15 m inside its walls; random starts, each with its heading
    // (`--start X,Y,DEG`), and goals inside the margin, on the batch step `sim --headless`
    // runs at.
    let mut rng = rand::rngs::StdRng::seed_from_u64(40);
    let (mut reached, mut fenced_runs) = (0, 0);
    for k in 0..40 {
        let start = Vec2::new(rng.random_range(0.9..3.1), rng.random_range(0.9..2.1));
        let start_heading_rad = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        let goal = Vec2::new(rng.random_range(0.3..3.7), rng.random_range(0.3..2.7));
        let mut spec = RunSpec::new(Fish::prototype()).at_batch_step();
        spec.servo = ServoModel::Torque;
        spec.goal_m = Some(goal);
        spec.in_tank = Some(InTank {
            start_m: start,
            start_heading_rad,
            fence: Geofence::of_floor((4.0, 3.0), 0.15),
        });
        let mut first_heading_rad = None;
        let o = run_headless(&spec, &mut |x| {
            first_heading_rad.get_or_insert(x.heading_rad);
        })
        .unwrap();
        // The fish starts heading as asked.
        let first = first_heading_rad.expect("a sample");
        assert!(
            (first - start_heading_rad).abs() < 0.02,
            "run {k}: started at {first} rad, asked {start_heading_rad}"
        );
        let nav = o.navigation.expect("a navigation run reports");
        let fence = nav.fence.as_ref().expect("in a tank, the fence reports");
        assert!(
            fence.closest_to_wall_m > 0.0,
            "run {k} from {start:?} to {goal:?}: the nose reached a wall ({:.3} m); {:#?}",
            fence.closest_to_wall_m,
            fence.events
        );
        // Past the margin only where the fence acted.
        if fence.closest_to_wall_m < 0.15 {
            assert!(
                !fence.events.is_empty(),
                "run {k}: {:.3} m from a wall and the fence said nothing",
                fence.closest_to_wall_m
            );
        }
        assert!(
            o.duration_run_s <= 61.0,
            "run {k}: neither reached nor given up in {:.1} s",
            o.duration_run_s
        );
        reached += usize::from(nav.arrived);
        fenced_runs += usize::from(!fence.events.is_empty());
    }
    println!(
        "40 headless runs in a 4 x 3 m tank: {reached} reached, the fence acted in {fenced_runs}"
    );
    assert!(reached >= 30, "only {reached} of 40 goals reached");
}

/// One random start and goal in a 4 x 3 m tank for [`never_meets_the_wall`]:
/// the start inside the margin with room for the body, any heading, and a way out from rest.
fn tank_start_and_goal(
    rng: &mut rand::rngs::StdRng,
    fence: &Geofence,
    base: &ClosedLoopSpec,
    table: &robofish::control::geofence::EscapeTable,
) -> (Vec2, f64, [f64; 2]) {
    let [x0, x1, y0, y1] = fence.inner_m();
    let bl = body_length_m();
    loop {
        let head = Vec2::new(
            rng.random_range(x0 + 0.5 * bl..x1 - 0.5 * bl),
            rng.random_range(y0 + 0.5 * bl..y1 - 0.5 * bl),
        );
        let heading = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        let goal = [rng.random_range(x0..x1), rng.random_range(y0..y1)];
        if way_out_at_rest(fence, base, table, head, heading) {
            return (head, heading, goal);
        }
    }
}

#[test]
fn through_the_tank_camera_the_nose_never_meets_the_wall_from_a_hundred_random_goals() {
    never_meets_the_wall(30.0);
}

#[test]
fn through_a_slow_camera_the_nose_never_meets_the_wall_from_a_hundred_random_goals() {
    never_meets_the_wall(10.0);
}

/// A 4 x 3 m tank, the margin 0.15 m; a hundred random starts and goals inside the margin,
/// swum through the pose camera at `fps` (its two frames of latency 0.2 s at 10 fps). The nose
/// never reaches a wall; it crosses the margin only after the fence has said it turns or
/// stops; and every goal is reached, or given up saying so, within 60 s of the loop taking
/// over. Arrived, the fish circles there, the fence on.
fn never_meets_the_wall(fps: f64) {
    let fence = Geofence::of_floor((4.0, 3.0), 0.15);
    let base = spec(Task::HoldHeading(None), 63.0);
    let table = escapes_of(&base);
    let mut failures = Vec::new();
    {
        let mut rng = rand::rngs::StdRng::seed_from_u64(fps as u64);
        let (mut reached, mut gave_up, mut fenced, mut stops) = (0, 0, 0, 0);
        let mut closest_wall = f64::INFINITY;
        for k in 0..100 {
            let (head, heading, goal) = tank_start_and_goal(&mut rng, &fence, &base, &table);
            // TANK_RUN=FPS,K swims that run alone and prints its events and path.
            let printed = std::env::var("TANK_RUN").ok();
            if printed.as_ref().is_some_and(|r| *r != format!("{fps},{k}")) {
                continue;
            }
            let mut s = spec(Task::Route(vec![goal]), 63.0);
            s.start_head_m = head;
            s.start_heading_rad = heading;
            s.fence = Some(fence);
            s.camera.fps = fps;
            s.camera.seed = 1000 + k;
            let o = run(&s).unwrap();
            let what = format!(
                "{fps} fps, run {k} from ({:.2}, {:.2}) heading {:.0} deg to ({:.2}, {:.2})",
                head.x,
                head.y,
                heading.to_degrees(),
                goal[0],
                goal[1]
            );
            if printed.is_some() {
                print_run(&o, 5);
            }
            let first_fence_word = o
                .events
                .iter()
                .find(|(_, e)| e.starts_with("geofence:"))
                .map(|(t, _)| *t);
            for x in &o.samples {
                let wall = fence.nearest_wall(x.nose_m).1 + fence.margin_m;
                closest_wall = closest_wall.min(wall);
                if wall <= 0.0 {
                    failures.push(format!("{what}: the nose at the wall at {:.2} s", x.time_s));
                    break;
                }
                if !fence.inside(x.nose_m) && first_fence_word.is_none_or(|t| t > x.time_s) {
                    failures.push(format!(
                        "{what}: past the margin at {:.2} s, the fence silent",
                        x.time_s
                    ));
                    break;
                }
            }
            let ended = o.arrived_s.or(o.gave_up_s).or(o.fence_stop_s);
            // A waypoint is given up 60 s after the loop first steers to it.
            if ended.is_none_or(|t| t > s.engage_s + 60.5) {
                failures.push(format!(
                    "{what}: neither reached nor given up in 60 s ({})",
                    o.final_mode
                ));
            }
            if o.gave_up_s.is_some() && !o.events.iter().any(|(_, e)| e.starts_with("gave up:")) {
                failures.push(format!("{what}: given up without a word"));
            }
            reached += usize::from(o.arrived_s.is_some());
            gave_up += usize::from(o.gave_up_s.is_some());
            stops += usize::from(o.fence_stop_s.is_some());
            fenced += usize::from(first_fence_word.is_some());
        }
        println!(
            "{fps} fps: {reached} of 100 goals reached, {gave_up} given up, {stops} fence stops; \
             the fence acted in {fenced}; the nose came within {:.0} mm of a wall",
            1e3 * closest_wall
        );
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
