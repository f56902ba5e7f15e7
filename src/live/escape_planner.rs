//! The geofence's escape turns for the gait being swum, worked out on a thread of their own
//! (docs/navigation.md). Swimming them takes the simulator 60 to 120 ms on an idle machine and
//! several times that on a busy one: done on the interface's thread as the operator engages the
//! loop, it froze the screen and starved the camera's poses, and the loop then judged its queued
//! ticks without them. Here a gait's table is asked for as soon as the operator's gait is known
//! (each tick), swum in the background, and kept: engaging the loop never waits for it, and a
//! gait swum once is never swum again.

use crate::control::geofence::EscapeTable;
use crate::model::{Fish, HydroModel, ServoModel, SwimSettings};
use crate::sim::manoeuvre::ManoeuvreTable;
use std::sync::mpsc::{Receiver, TryRecvError, channel};

/// What a gait's escapes depend on: its shape and frequency, and the water's model (not the
/// steering, which the escapes set themselves).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaitKey {
    pub settings: SwimSettings,
    pub hydro: HydroModel,
}

impl GaitKey {
    pub fn new(settings: &SwimSettings, hydro: HydroModel) -> Self {
        Self {
            settings: SwimSettings {
                steering_rad: 0.0,
                ..*settings
            },
            hydro,
        }
    }
}

/// Why a table never came.
const THREAD_GONE: &str = "the escapes' thread ended without them";

/// Gaits whose tables are kept.
const KEPT: usize = 16;

/// The escapes of the gaits asked for.
pub struct EscapePlanner {
    fish: Fish,
    /// The tables swum, newest last.
    swum: Vec<(GaitKey, EscapeTable)>,
    /// The gait being swum, and where its table will come.
    swimming: Option<(GaitKey, Receiver<Result<EscapeTable, String>>)>,
    /// The gait asked for while another was being swum: swum next.
    queued: Option<GaitKey>,
}

impl std::fmt::Debug for EscapePlanner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("EscapePlanner")
            .field("swum", &self.swum.len())
            .field("swimming", &self.swimming.as_ref().map(|(k, _)| k))
            .finish()
    }
}

impl EscapePlanner {
    pub fn new(fish: &Fish) -> Self {
        Self {
            fish: fish.clone(),
            swum: Vec::new(),
            swimming: None,
            queued: None,
        }
    }

    /// `key`'s table is wanted: swum in the background unless it is swum or being swum.
    pub fn want(&mut self, key: GaitKey) {
        if self.table(&key).is_some() || self.swimming.as_ref().is_some_and(|(k, _)| *k == key) {
            return;
        }
        if self.swimming.is_some() {
            self.queued = Some(key);
            return;
        }
        let (tx, rx) = channel();
        let fish = self.fish.clone();
        let spawned = std::thread::Builder::new()
            .name("fence escapes".into())
            .spawn(move || {
                let _ = tx.send(swim_escapes(&fish, &key.settings, key.hydro));
            });
        match spawned {
            Ok(_) => self.swimming = Some((key, rx)),
            // No thread to be had: swum here, once (the old way, rather than no fence).
            Err(_) => {
                if let Ok(t) = swim_escapes(&self.fish, &key.settings, key.hydro) {
                    self.keep(key, t);
                }
            }
        }
    }

    /// Takes a table that has come. Returns the gait and why, if its escapes cannot be swum.
    pub fn poll(&mut self) -> Option<(GaitKey, String)> {
        let result = match self.swimming.as_ref()?.1.try_recv() {
            Ok(result) => result,
            Err(TryRecvError::Empty) => return None,
            Err(TryRecvError::Disconnected) => Err(THREAD_GONE.into()),
        };
        self.settle(result)
    }

    /// Waits for the tables being swum and queued (a test's, a benchmark's): what
    /// [`EscapePlanner::poll`] would give once they came, the first refusal if any.
    pub fn finish(&mut self) -> Option<(GaitKey, String)> {
        let mut refused = None;
        while let Some((_, rx)) = &self.swimming {
            let result = rx.recv().unwrap_or_else(|_| Err(THREAD_GONE.into()));
            refused = refused.or(self.settle(result));
        }
        refused
    }

    /// The table being swum has come (or failed): kept, and the queued gait started.
    fn settle(&mut self, result: Result<EscapeTable, String>) -> Option<(GaitKey, String)> {
        let (key, _) = self.swimming.take()?;
        let failed = match result {
            Ok(table) => {
                self.keep(key, table);
                None
            }
            Err(why) => Some((key, why)),
        };
        if let Some(next) = self.queued.take() {
            self.want(next);
        }
        failed
    }

    /// `key`'s table, if it has been swum.
    pub fn table(&self, key: &GaitKey) -> Option<&EscapeTable> {
        self.swum
            .iter()
            .rev()
            .find(|(k, _)| k == key)
            .map(|(_, t)| t)
    }

    /// Whether `key`'s table is being swum now or waits its turn.
    pub fn pending(&self, key: &GaitKey) -> bool {
        self.swimming.as_ref().is_some_and(|(k, _)| k == key) || self.queued == Some(*key)
    }

    fn keep(&mut self, key: GaitKey, table: EscapeTable) {
        self.swum.retain(|(k, _)| *k != key);
        self.swum.push((key, table));
        if self.swum.len() > KEPT {
            self.swum.remove(0);
        }
    }
}

/// The fence's escapes for `settings` (the turn at the fence's bias, on the torque-limited
/// servo the tank has).
pub fn swim_escapes(
    fish: &Fish,
    settings: &SwimSettings,
    hydro: HydroModel,
) -> Result<EscapeTable, String> {
    ManoeuvreTable::swim(
        fish,
        settings,
        hydro,
        ServoModel::Torque,
        fish.steering.fence_bias_rad,
    )
    .map(|t| t.escapes)
    .map_err(|e| format!("the geofence cannot swim this gait's turns: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gaits_escapes_are_swum_in_the_background_once_and_are_the_simulators() {
        let fish = Fish::prototype();
        let mut planner = EscapePlanner::new(&fish);
        let slow = SwimSettings::defaults(&fish);
        let fast = SwimSettings {
            frequency_hz: 1.6,
            steering_rad: 0.1,
            ..slow
        };
        let (a, b) = (
            GaitKey::new(&slow, HydroModel::Lighthill),
            GaitKey::new(&fast, HydroModel::Lighthill),
        );
        planner.want(a);
        // Asked while the first is swum: queued, not lost, not swum twice.
        planner.want(b);
        planner.want(b);
        assert!(planner.pending(&a) && planner.pending(&b));
        assert!(planner.table(&a).is_none());
        assert_eq!(planner.finish(), None);
        let want_a = swim_escapes(&fish, &slow, HydroModel::Lighthill).unwrap();
        let want_b = swim_escapes(&fish, &fast, HydroModel::Lighthill).unwrap();
        assert_eq!(planner.table(&a), Some(&want_a));
        assert_eq!(planner.table(&b), Some(&want_b));
        assert_ne!(want_a, want_b);
        // The steering is not the gait's: the same table.
        let steered = GaitKey::new(
            &SwimSettings {
                steering_rad: -0.2,
                ..slow
            },
            HydroModel::Lighthill,
        );
        planner.want(steered);
        assert!(!planner.pending(&steered));
        assert_eq!(planner.table(&steered), Some(&want_a));
    }

    #[test]
    fn a_gait_whose_escapes_cannot_be_swum_is_told() {
        let fish = Fish::prototype();
        let mut planner = EscapePlanner::new(&fish);
        let bad = SwimSettings {
            wavelength_m: -1.0,
            ..SwimSettings::defaults(&fish)
        };
        let key = GaitKey::new(&bad, HydroModel::Lighthill);
        planner.want(key);
        let (gait, why) = planner.finish().expect("refused");
        assert_eq!(gait, key);
        assert!(
            why.contains("the geofence cannot swim this gait's turns"),
            "{why}"
        );
        assert!(planner.table(&key).is_none());
    }
}
