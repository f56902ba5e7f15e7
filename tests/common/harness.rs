//! The interface wired to a controller and a simulated fish, stepped by hand (no terminal, no
//! clock), for tests that drive it with keys.

use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use ratatui::Terminal;
use ratatui::backend::TestBackend;
use robofish::backends::sim::SimBackend;
use robofish::config::FishFile;
use robofish::config::profile::Profile;
use robofish::control::{Controller, OperatorCommand};
use robofish::live::Stepper;
use robofish::model::{FishModel, HydroModel, ServoModel};
use robofish::sim::SwimSettings;
use robofish::tui::app::{App, Effect};
use robofish::tui::keys::action_for;
use robofish::tui::view;
use std::path::PathBuf;

/// The interface wired to a controller and a simulated fish, stepped by hand.
pub struct Harness {
    pub app: App,
    pub stepper: Stepper<SimBackend>,
    pending: Vec<OperatorCommand>,
    /// Each tick, the simulated fish's own head pose goes to the closed loop, as a camera
    /// that measures it exactly and at once would give it.
    pub poses_to_the_loop: bool,
    /// Where the simulated fish's world origin is on the tank's floor, for the poses fed to
    /// the loop (m).
    pub pose_offset_m: [f64; 2],
}

impl Harness {
    pub fn new() -> Self {
        let file = FishFile::prototype();
        let start = SwimSettings::defaults(&file.fish);
        let model = FishModel::new(file.fish.clone(), HydroModel::Lighthill, ServoModel::Lag);
        let backend = SimBackend::new(model, &start, file.dt_s, file.calibration).unwrap();
        let controller =
            Controller::new(file.fish.clone(), file.limits, start, HydroModel::Lighthill);
        let app = App::new(
            "sim",
            file,
            Some(PathBuf::from("logs/20261214-120000-sim.rrd")),
        );
        let mut h = Self {
            app,
            stepper: Stepper::new(controller, backend),
            pending: vec![],
            poses_to_the_loop: false,
            pose_offset_m: [0.0, 0.0],
        };
        h.run(1);
        h
    }

    pub fn key(&mut self, code: KeyCode, modifiers: KeyModifiers) -> Vec<Effect> {
        let Some(action) = action_for(&self.app.mode, KeyEvent::new(code, modifiers)) else {
            return vec![];
        };
        let effects = self.app.update(action);
        self.route(&effects);
        effects
    }

    /// Keys that arrived together, handled as the runtime handles one turn's batch.
    pub fn keys_at_once(&mut self, keys: &[KeyEvent]) -> Vec<Effect> {
        let effects = self.app.on_keys(keys);
        self.route(&effects);
        effects
    }

    pub fn press(&mut self, c: char) -> Vec<Effect> {
        self.key(KeyCode::Char(c), KeyModifiers::NONE)
    }

    /// Runs control ticks of 20 ms, applying the keys' commands at the first.
    pub fn run(&mut self, ticks: usize) {
        for _ in 0..ticks {
            let pending = std::mem::take(&mut self.pending);
            self.stepper.apply_batch(pending);
            let s = self.stepper.step(0.02).unwrap();
            if self.poses_to_the_loop
                && let (Some(g), Some(p)) = (&mut self.app.guidance, &s.telemetry.physics)
            {
                let mut pose = exact_pose(p);
                pose.head_m[0] += self.pose_offset_m[0];
                pose.head_m[1] += self.pose_offset_m[1];
                g.on_pose(&pose);
            }
            let effects = self.app.on_snapshot(s);
            self.route(&effects);
        }
    }

    /// What the runtime does with an update's effects that reach the control loop: commands
    /// are applied at the next tick, notes go to its event log.
    fn route(&mut self, effects: &[Effect]) {
        for e in effects {
            match e {
                Effect::Send(c) => self.pending.push(c.clone()),
                Effect::Note(warning, text) => self.stepper.note(robofish::control::ControlEvent {
                    warning: *warning,
                    text: text.clone(),
                }),
                _ => {}
            }
        }
    }

    pub fn screen(&self, width: u16, height: u16) -> String {
        let mut t = Terminal::new(TestBackend::new(width, height)).unwrap();
        t.draw(|f| view::draw(f, &self.app)).unwrap();
        t.backend().to_string()
    }
}

impl Harness {
    /// Presses `c` and returns the profile its effect saves.
    pub fn saved_profile_on(&mut self, c: char) -> Profile {
        self.press(c)
            .into_iter()
            .find_map(|e| match e {
                Effect::SaveProfile(p) => Some(p),
                _ => None,
            })
            .expect("the key saves a profile")
    }
}

/// The head link's pose as a perfect camera would measure it.
fn exact_pose(p: &robofish::sim::StepSample) -> robofish::vision::MeasuredPose {
    let head = [p.chain.head_m.x, p.chain.head_m.y];
    robofish::vision::MeasuredPose {
        time_s: p.time_s,
        head_m: head,
        heading_rad: p.heading_rad,
        tail_m: None,
        tail_heading_rad: None,
        bend_rad: None,
        head_tag: robofish::vision::pose::FloorTag {
            centre_m: head,
            angle_rad: p.heading_rad,
            side_m: 0.05,
            decision_margin: 100.0,
        },
        tail_tag: None,
    }
}
