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
        };
        h.run(1);
        h
    }

    pub fn key(&mut self, code: KeyCode, modifiers: KeyModifiers) -> Vec<Effect> {
        let Some(action) = action_for(&self.app.mode, KeyEvent::new(code, modifiers)) else {
            return vec![];
        };
        let effects = self.app.update(action);
        for e in &effects {
            if let Effect::Send(c) = e {
                self.pending.push(c.clone());
            }
        }
        effects
    }

    /// Keys that arrived together, handled as the runtime handles one turn's batch.
    pub fn keys_at_once(&mut self, keys: &[KeyEvent]) -> Vec<Effect> {
        let effects = self.app.on_keys(keys);
        for e in &effects {
            if let Effect::Send(c) = e {
                self.pending.push(c.clone());
            }
        }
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
            self.app.on_snapshot(s);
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
