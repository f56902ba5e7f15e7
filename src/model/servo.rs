//! The joint servo (docs/model.md section 3): a first-order lag that saturates smoothly at the servo's
//! top speed, or an ideal servo that follows its command exactly.

use super::fish::ServoSpec;

#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
/// How the joints follow their commands (docs/model.md section 3).
pub enum ServoModel {
    /// `q' = w_max tanh((q_c - q) / (tau_s w_max))`.
    #[default]
    Lag,
    /// `q = q_c`, with its derivatives.
    Ideal,
}

impl ServoModel {
    /// `lag` or `ideal`, as the flags write it.
    pub fn name(self) -> &'static str {
        match self {
            ServoModel::Lag => "lag",
            ServoModel::Ideal => "ideal",
        }
    }
}

impl std::str::FromStr for ServoModel {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "lag" => Ok(ServoModel::Lag),
            "ideal" => Ok(ServoModel::Ideal),
            _ => Err(format!("unknown servo model '{s}': expected lag or ideal")),
        }
    }
}

/// Joint rate and acceleration of the lag servo at angle `q_rad` following a command with value
/// `command_rad` and rate `command_rate_rad_s`.
#[inline]
pub fn lag_response(
    spec: &ServoSpec,
    q_rad: f64,
    command_rad: f64,
    command_rate_rad_s: f64,
) -> (f64, f64) {
    let w_max = spec.max_rate_rad_s;
    let tau = spec.time_constant_s;
    let t = ((command_rad - q_rad) / (tau * w_max)).tanh();
    let rate = w_max * t;
    let acceleration = (1.0 - t * t) * (command_rate_rad_s - rate) / tau;
    (rate, acceleration)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPEC: ServoSpec = ServoSpec {
        time_constant_s: 0.02,
        max_rate_rad_s: 5.24,
        stall_torque_n_m: 1.11,
    };

    #[test]
    fn small_errors_behave_as_a_first_order_lag() {
        let (rate, _) = lag_response(&SPEC, 0.0, 1e-4, 0.0);
        assert!((rate / (1e-4 / 0.02) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn large_errors_saturate_below_the_top_speed() {
        for err in [0.5, 2.0, -3.0, 50.0] {
            let (rate, _) = lag_response(&SPEC, 0.0, err, 0.0);
            assert!(rate.abs() <= SPEC.max_rate_rad_s);
            assert!(rate.signum() == f64::signum(err));
        }
    }

    #[test]
    fn names_parse() {
        assert_eq!("ideal".parse::<ServoModel>(), Ok(ServoModel::Ideal));
        assert!("fast".parse::<ServoModel>().is_err());
    }
}
