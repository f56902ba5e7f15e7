//! From a tracker's image axes to the tank's floor: through the tank's calibration (a
//! homography, the lens, and the parallax of points above the floor), or a plain scale.

use super::track::SourceUnits;
use crate::vision::floor::FloorMap;
use nalgebra::Vector2;

/// How a tracker's positions become metres on the tank's floor.
#[derive(Clone, Debug)]
pub enum ToTank {
    /// The tank's calibration (`tank.toml`): pixels through its homography, for points
    /// `height_m` above the floor; TRex's centimetres back to pixels through its
    /// `cm_per_pixel` first.
    Floor {
        /// The calibrated floor.
        map: Box<FloorMap>,
        /// The tracked points' height above the calibrated plane, metres.
        height_m: f64,
        /// TRex's `cm_per_pixel`, for a TRex track.
        cm_per_px: Option<f64>,
    },
    /// A plain scale, metres a pixel, on the image's axes with y turned up (the image's y runs
    /// down, the tank's up); TRex's centimetres are taken as they are (cm / 100).
    Scale {
        /// Metres a pixel.
        m_per_px: f64,
    },
    /// No calibration given: only a track already in metres, or TRex's centimetres.
    Unscaled,
}

impl ToTank {
    /// A point in `units` on the floor, metres.
    pub fn apply(&self, units: SourceUnits, p: [f64; 2]) -> Result<[f64; 2], String> {
        match (self, units) {
            (_, SourceUnits::TankMetres) => Ok(p),
            (
                ToTank::Floor {
                    map,
                    height_m,
                    cm_per_px,
                },
                units,
            ) => {
                let px = match units {
                    SourceUnits::Pixels => p,
                    SourceUnits::Centimetres => {
                        let Some(c) = cm_per_px else {
                            return Err("a TRex track through the tank's calibration needs the \
                                        cm_per_pixel TRex used: give --cm-per-pixel"
                                .into());
                        };
                        [p[0] / c, p[1] / c]
                    }
                    SourceUnits::TankMetres => return Ok(p),
                };
                let m = map.floor_point(Vector2::new(px[0], px[1]), *height_m);
                Ok([m.x, m.y])
            }
            (ToTank::Scale { m_per_px }, SourceUnits::Pixels) => {
                Ok([p[0] * m_per_px, -p[1] * m_per_px])
            }
            (ToTank::Scale { .. } | ToTank::Unscaled, SourceUnits::Centimetres) => {
                Ok([p[0] / 100.0, -p[1] / 100.0])
            }
            (ToTank::Unscaled, SourceUnits::Pixels) => Err("the track is in pixels: give the \
                 tank's calibration (--tank tank.toml) or a scale (--scale M_PER_PX)"
                .into()),
        }
    }
}
