//! The geofence from tick to tick (docs/navigation.md): the bias the fish has (the biases it
//! was commanded, through the steering's lag) and the bias its turn has caught up with, the
//! side a turn in progress keeps to, and the fence's verdict on the fish now with what to tell
//! the operator. One keeper for the live loop ([`super::guidance::Guidance`], on the camera's
//! poses) and for a headless navigation run (`sim --headless --goal --tank`, on the simulated
//! fish's own).

use super::geofence::{EscapeTable, FenceAction, FishNow, Geofence};
use crate::model::Vec2;

/// The fence's state.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FenceKeeper {
    /// The side the fence's turn in progress circles to (+1 left, -1 right), kept until the
    /// fence is clear, so that the turn does not flip between two walls.
    turn_side: Option<f64>,
    /// The bias the fish has (rad): the biases commanded, through the steering's lag.
    pub bias_estimate_rad: f64,
    /// The bias the fish's turn has caught up with: the bias estimate through the body's yaw
    /// response (taken as a second lag of the steering's time constant).
    pub turning_estimate_rad: f64,
    last_tick_s: Option<f64>,
}

/// Where the fish is as the fence judges it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FishSeen {
    pub head_m: Vec2,
    pub heading_rad: f64,
    pub speed_m_s: f64,
    /// From the head's centre to the nose (m).
    pub nose_ahead_m: f64,
    /// How old the pose this was carried on from is (s; 0 where the fish is known now).
    pub late_s: f64,
}

impl FishSeen {
    pub fn nose_m(&self) -> Vec2 {
        self.head_m + Vec2::new(self.heading_rad.cos(), self.heading_rad.sin()) * self.nose_ahead_m
    }
}

impl FenceKeeper {
    /// A tick at `time_s`: the fish was commanded `bias_in_effect_rad` since the last one.
    pub fn follow_bias(
        &mut self,
        time_s: f64,
        bias_in_effect_rad: f64,
        steering_time_constant_s: f64,
    ) {
        if let Some(t0) = self.last_tick_s {
            let dt = (time_s - t0).max(0.0);
            let keep = (-dt / steering_time_constant_s.max(1e-3)).exp();
            self.bias_estimate_rad =
                bias_in_effect_rad + (self.bias_estimate_rad - bias_in_effect_rad) * keep;
            self.turning_estimate_rad = self.bias_estimate_rad
                + (self.turning_estimate_rad - self.bias_estimate_rad) * keep;
        }
        self.last_tick_s = Some(time_s);
    }

    /// The fence's verdict on `fish` steered with `mode_bias_rad`, and what changed for the
    /// operator.
    pub fn judge(
        &mut self,
        fence: &Geofence,
        fish: &FishSeen,
        mode_bias_rad: f64,
        escapes: &EscapeTable,
        fence_bias_rad: f64,
    ) -> (FenceAction, Vec<String>) {
        let now = FishNow {
            head_m: fish.head_m,
            heading_rad: fish.heading_rad,
            speed_m_s: fish.speed_m_s,
            bias_rad: self.bias_estimate_rad,
            turning_rad: self.turning_estimate_rad,
            nose_ahead_m: fish.nose_ahead_m,
        };
        let verdict = fence.judge(
            &now,
            mode_bias_rad,
            escapes,
            fence_bias_rad,
            self.turn_side,
            fish.late_s,
        );
        let mut events = Vec::new();
        match verdict {
            FenceAction::Clear => {
                if self.turn_side.take().is_some() {
                    events.push("geofence: clear again; the mode steers".to_string());
                }
            }
            FenceAction::TurnAway {
                bias_rad,
                plan,
                wall,
                ..
            } => {
                if self.turn_side.is_none() {
                    events.push(format!(
                        "geofence: turning {} away from the {} at {:.2} m/s",
                        if bias_rad > 0.0 { "left" } else { "right" },
                        wall.name(),
                        fish.speed_m_s
                    ));
                }
                self.turn_side = Some(plan.side);
            }
            FenceAction::Stop { wall, clearance_m } => {
                events.push(format!(
                    "geofence: {:.2} m from the {}'s margin at {:.2} m/s, no turn keeps the nose \
                     off the wall: tail stopped, E-STOP",
                    clearance_m,
                    wall.name(),
                    fish.speed_m_s
                ));
                self.turn_side = None;
            }
        }
        (verdict, events)
    }
}
