//! The tank file (`tank.toml`): the floor the camera looks at, the tags placed on it at known
//! positions, the height of the fish's markers above it, the camera's lens when it is known, and
//! the calibration `robofish camera calibrate` writes (the homography from the image to the
//! floor). Every number is located in messages, as in the fish file.

use super::checker::Checker;
use super::error::FileError;
use serde::Deserialize;
use std::path::{Path, PathBuf};
use toml::Spanned;

type Num = Spanned<f64>;

/// The shortest focal length a lens may have, in pixels (a fisheye on the smallest frame
/// tracked, 16 pixels across).
pub const MIN_FOCAL_PX: f64 = 10.0;
/// The longest, in pixels (a long telephoto on a large sensor).
pub const MAX_FOCAL_PX: f64 = 1e6;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTank {
    name: Option<String>,
    floor: RawFloor,
    markers: RawMarkers,
    camera: Option<RawCamera>,
    #[serde(default)]
    corner_tag: Vec<RawCornerTag>,
    calibration: Option<RawCalibration>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFloor {
    length_m: Num,
    width_m: Num,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMarkers {
    height_m: Num,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCamera {
    fx_px: Option<Num>,
    fy_px: Option<Num>,
    cx_px: Option<Num>,
    cy_px: Option<Num>,
    k1: Option<Num>,
    k2: Option<Num>,
    height_m: Option<Num>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCornerTag {
    id: Spanned<i64>,
    x_m: Num,
    y_m: Num,
    size_m: Num,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCalibration {
    homography: Spanned<Vec<Vec<f64>>>,
    image_width_px: Spanned<i64>,
    image_height_px: Spanned<i64>,
    rms_error_mm: Option<Num>,
    normalised: Option<bool>,
}

/// The camera's lens: focal lengths and principal point in pixels, radial distortion.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct LensSpec {
    /// Focal length along the image's rows, in pixels.
    pub fx_px: f64,
    /// Focal length along its columns, in pixels.
    pub fy_px: f64,
    /// The principal point's column.
    pub cx_px: f64,
    /// The principal point's row.
    pub cy_px: f64,
    /// Radial distortion `k1` (Brown's model, as OpenCV's).
    pub k1: f64,
    /// Radial distortion `k2`.
    pub k2: f64,
}

/// A tag lying on the floor at a known place, for the calibration.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct CornerTag {
    /// Its tag36h11 id.
    pub id: u32,
    /// Its centre on the floor, in the tank's frame (m).
    pub x_m: f64,
    /// The same, along `Y`.
    pub y_m: f64,
    /// Its size (the black border's width), m.
    pub size_m: f64,
}

/// The calibration written into the file: the image to the floor.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct StoredCalibration {
    /// Row-major, from image points to floor metres.
    pub homography: [[f64; 3]; 3],
    /// The image side is the lens's normalised coordinates (the distortion taken out), not
    /// pixels: with a known lens.
    pub normalised: bool,
    /// The image size it was made for, in pixels.
    pub image_size_px: (u32, u32),
    /// Its residual over the points it was fitted to, if known.
    pub rms_error_mm: Option<f64>,
}

/// A loaded and validated tank file.
#[derive(Clone, Debug, PartialEq)]
pub struct TankFile {
    /// Where it was read from (for messages and for writing the calibration back).
    pub path: PathBuf,
    /// Its text, verbatim.
    pub text: String,
    /// `name`.
    pub name: String,
    /// The floor's extent along `X` and `Y` from the origin, m.
    pub floor_m: (f64, f64),
    /// How far above the floor the fish's markers ride, m (their parallax is corrected).
    pub marker_height_m: f64,
    /// The lens, when `[camera]` gives it.
    pub lens: Option<LensSpec>,
    /// The camera's height above the floor, m, when given (needed without a lens).
    pub camera_height_m: Option<f64>,
    /// The tags on the floor.
    pub corner_tags: Vec<CornerTag>,
    /// The calibration, once made.
    pub calibration: Option<StoredCalibration>,
}

impl Checker<'_> {
    fn lens(&self, c: &RawCamera) -> Result<Option<LensSpec>, FileError> {
        let given = [&c.fx_px, &c.fy_px, &c.cx_px, &c.cy_px];
        let n = given.iter().filter(|v| v.is_some()).count();
        if n == 0 {
            return Ok(None);
        }
        let need = |key: &str, v: &Option<Num>| {
            v.clone().ok_or_else(|| FileError::Invalid {
                path: self.path.to_path_buf(),
                line: 1,
                column: 1,
                key: format!("camera.{key}"),
                value: "missing".into(),
                allowed: "a lens needs fx_px, fy_px, cx_px and cy_px together".into(),
            })
        };
        let px = |key: &str, v: &Option<Num>, lo: f64, hi: f64| -> Result<f64, FileError> {
            self.within(&format!("camera.{key}"), &need(key, v)?, lo, hi, "pixels")
        };
        let k = |key: &str, v: &Option<Num>| -> Result<f64, FileError> {
            match v {
                Some(v) => self.within(&format!("camera.{key}"), v, -2.0, 2.0, ""),
                None => Ok(0.0),
            }
        };
        Ok(Some(LensSpec {
            // A focal length in pixels: from a fisheye's on the smallest frame tracked (10) to
            // a long telephoto's; 0 would put the whole floor at the principal point.
            fx_px: px("fx_px", &c.fx_px, MIN_FOCAL_PX, MAX_FOCAL_PX)?,
            fy_px: px("fy_px", &c.fy_px, MIN_FOCAL_PX, MAX_FOCAL_PX)?,
            cx_px: px("cx_px", &c.cx_px, 0.0, 1e5)?,
            cy_px: px("cy_px", &c.cy_px, 0.0, 1e5)?,
            k1: k("k1", &c.k1)?,
            k2: k("k2", &c.k2)?,
        }))
    }

    fn corner_tags(&self, raw: &[RawCornerTag]) -> Result<Vec<CornerTag>, FileError> {
        let mut tags: Vec<CornerTag> = vec![];
        for (i, t) in raw.iter().enumerate() {
            let key = |k: &str| format!("corner_tag[{i}].{k}");
            let id = *t.id.get_ref();
            if !(0..587).contains(&id) {
                return Err(self.invalid(
                    &key("id"),
                    t.id.span(),
                    id.to_string(),
                    "it must be a tag36h11 id, from 0 to 586".into(),
                ));
            }
            if let Some(j) = tags.iter().position(|o| i64::from(o.id) == id) {
                return Err(self.invalid(
                    &key("id"),
                    t.id.span(),
                    id.to_string(),
                    format!("corner_tag[{j}] has that id already: each tag must be another"),
                ));
            }
            tags.push(CornerTag {
                id: id as u32,
                x_m: self.within(&key("x_m"), &t.x_m, -100.0, 100.0, "m")?,
                y_m: self.within(&key("y_m"), &t.y_m, -100.0, 100.0, "m")?,
                size_m: self.within(&key("size_m"), &t.size_m, 0.005, 1.0, "m")?,
            });
        }
        Ok(tags)
    }

    fn calibration(&self, c: &RawCalibration) -> Result<StoredCalibration, FileError> {
        let rows = c.homography.get_ref();
        let mut h = [[0.0; 3]; 3];
        let bad = || {
            self.invalid(
                "calibration.homography",
                c.homography.span(),
                "the matrix".into(),
                "it must be three rows of three finite numbers, as `robofish camera \
                 calibrate` writes it"
                    .into(),
            )
        };
        if rows.len() != 3 || rows.iter().any(|r| r.len() != 3) {
            return Err(bad());
        }
        for (i, r) in rows.iter().enumerate() {
            for (j, x) in r.iter().enumerate() {
                if !x.is_finite() {
                    return Err(bad());
                }
                h[i][j] = *x;
            }
        }
        let size = |key: &str, v: &Spanned<i64>| -> Result<u32, FileError> {
            let x = *v.get_ref();
            if (1..=100_000).contains(&x) {
                Ok(x as u32)
            } else {
                Err(self.invalid(
                    &format!("calibration.{key}"),
                    v.span(),
                    x.to_string(),
                    "it must be from 1 to 100000 pixels".into(),
                ))
            }
        };
        Ok(StoredCalibration {
            homography: h,
            normalised: c.normalised.unwrap_or(false),
            image_size_px: (
                size("image_width_px", &c.image_width_px)?,
                size("image_height_px", &c.image_height_px)?,
            ),
            rms_error_mm: c
                .rms_error_mm
                .as_ref()
                .map(|v| self.within("calibration.rms_error_mm", v, 0.0, 1e6, "mm"))
                .transpose()?,
        })
    }
}

/// Whether any three of the tags' centres lie on a line (within a tenth of a millimetre over the
/// tags' spread): then four of them cannot fix the image-to-floor homography.
fn three_on_a_line(tags: &[CornerTag]) -> Option<(usize, usize, usize)> {
    let n = tags.len();
    for i in 0..n {
        for j in i + 1..n {
            for k in j + 1..n {
                let (a, b, c) = (tags[i], tags[j], tags[k]);
                let area =
                    ((b.x_m - a.x_m) * (c.y_m - a.y_m) - (b.y_m - a.y_m) * (c.x_m - a.x_m)).abs();
                let spread = ((b.x_m - a.x_m).hypot(b.y_m - a.y_m))
                    .max((c.x_m - a.x_m).hypot(c.y_m - a.y_m));
                if area <= 1e-4 * spread {
                    return Some((i, j, k));
                }
            }
        }
    }
    None
}

impl TankFile {
    /// Reads and validates the tank file at `path`.
    pub fn load(path: &Path) -> Result<Self, FileError> {
        let text = super::read::read_text(path)?;
        Self::parse(path, &text)
    }

    /// Validates `text`, the content of `path` (used in messages only).
    pub fn parse(path: &Path, text: &str) -> Result<Self, FileError> {
        let raw: RawTank = toml::from_str(text).map_err(|e| FileError::syntax(path, text, &e))?;
        let c = Checker { path, text };
        let floor_m = (
            c.within("floor.length_m", &raw.floor.length_m, 0.1, 100.0, "m")?,
            c.within("floor.width_m", &raw.floor.width_m, 0.1, 100.0, "m")?,
        );
        let marker_height_m = c.within("markers.height_m", &raw.markers.height_m, 0.0, 2.0, "m")?;
        let lens = match &raw.camera {
            Some(cam) => c.lens(cam)?,
            None => None,
        };
        let camera_height_m = match raw.camera.as_ref().and_then(|cam| cam.height_m.as_ref()) {
            Some(v) => Some(c.num_above(
                "camera.height_m",
                v,
                marker_height_m,
                "the markers' height above the floor",
            )?),
            None => None,
        };
        let corner_tags = c.corner_tags(&raw.corner_tag)?;
        if raw.corner_tag.len() == 4
            && let Some((i, j, k)) = three_on_a_line(&corner_tags)
        {
            return Err(c.invalid(
                &format!("corner_tag[{k}]"),
                raw.corner_tag[k].x_m.span(),
                format!("({}, {})", corner_tags[k].x_m, corner_tags[k].y_m),
                format!(
                    "corner_tag[{i}], corner_tag[{j}] and corner_tag[{k}] lie on a line: four tags \
                     fix the floor only if no three of them do (put them at the tank's corners)"
                ),
            ));
        }
        let calibration = raw
            .calibration
            .as_ref()
            .map(|cal| c.calibration(cal))
            .transpose()?;
        if let Some(cal) = &calibration
            && cal.normalised
            && lens.is_none()
        {
            return Err(FileError::Invalid {
                path: path.to_path_buf(),
                line: 1,
                column: 1,
                key: "calibration.normalised".into(),
                value: "true".into(),
                allowed: "a calibration of normalised coordinates needs the [camera] lens it \
                          was made with"
                    .into(),
            });
        }
        Ok(Self {
            path: path.to_path_buf(),
            text: text.to_string(),
            name: raw.name.unwrap_or_else(|| "unnamed tank".into()),
            floor_m,
            marker_height_m,
            lens,
            camera_height_m,
            corner_tags,
            calibration,
        })
    }
}

impl Checker<'_> {
    fn num_above(&self, key: &str, v: &Num, above: f64, what: &str) -> Result<f64, FileError> {
        let x = *v.get_ref();
        if x.is_finite() && x > above && x <= 100.0 {
            Ok(x)
        } else {
            Err(self.invalid(
                key,
                v.span(),
                super::error::number(x),
                format!("it must be above {what} ({above} m) and at most 100 m"),
            ))
        }
    }
}

/// The text of `tank` with its `[calibration]` replaced by `calibration` (the rest kept as
/// written), validated before it is returned.
pub fn with_calibration(
    tank: &TankFile,
    calibration: &StoredCalibration,
) -> Result<String, FileError> {
    let mut doc: toml_edit::DocumentMut =
        tank.text
            .parse()
            .map_err(|e: toml_edit::TomlError| FileError::Invalid {
                path: tank.path.clone(),
                line: 1,
                column: 1,
                key: "the file".into(),
                value: "".into(),
                allowed: e.to_string(),
            })?;
    let mut table = toml_edit::Table::new();
    let mut rows = toml_edit::Array::new();
    for r in calibration.homography {
        let mut row = toml_edit::Array::new();
        for x in r {
            row.push(x);
        }
        rows.push(row);
    }
    table["homography"] = toml_edit::value(rows);
    table["normalised"] = toml_edit::value(calibration.normalised);
    table["image_width_px"] = toml_edit::value(i64::from(calibration.image_size_px.0));
    table["image_height_px"] = toml_edit::value(i64::from(calibration.image_size_px.1));
    if let Some(rms) = calibration.rms_error_mm {
        table["rms_error_mm"] = toml_edit::value((rms * 1000.0).round() / 1000.0);
    }
    table
        .decor_mut()
        .set_prefix("\n# Written by `robofish camera calibrate`: from the image to the floor.\n");
    doc.insert("calibration", toml_edit::Item::Table(table));
    let text = doc.to_string();
    TankFile::parse(&tank.path, &text)?;
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TANK: &str = r#"
name = "test tank"
[floor]
length_m = 1.5
width_m = 0.9
[markers]
height_m = 0.05
[camera]
height_m = 1.5
[[corner_tag]]
id = 20
x_m = 0.0
y_m = 0.0
size_m = 0.06
[[corner_tag]]
id = 21
x_m = 1.5
y_m = 0.0
size_m = 0.06
[[corner_tag]]
id = 22
x_m = 1.5
y_m = 0.9
size_m = 0.06
[[corner_tag]]
id = 23
x_m = 0.0
y_m = 0.9
size_m = 0.06
"#;

    fn parse(text: &str) -> Result<TankFile, String> {
        TankFile::parse(Path::new("tank.toml"), text).map_err(|e| e.to_string())
    }

    #[test]
    fn a_tank_file_reads_and_takes_its_calibration() {
        let t = parse(TANK).unwrap();
        assert_eq!(t.corner_tags.len(), 4);
        assert_eq!(t.camera_height_m, Some(1.5));
        let cal = StoredCalibration {
            homography: [[1e-3, 0.0, -0.9], [0.0, -1e-3, 0.5], [0.0, 0.0, 1.0]],
            normalised: false,
            image_size_px: (1920, 1080),
            rms_error_mm: Some(0.25),
        };
        let text = with_calibration(&t, &cal).unwrap();
        let again = parse(&text).unwrap();
        assert_eq!(again.calibration, Some(cal));
        assert!(text.contains("name = \"test tank\""));
    }

    #[test]
    fn a_tag_twice_or_three_on_a_line_are_refused_by_name() {
        let twice = TANK.replacen("id = 21", "id = 20", 1);
        let e = parse(&twice).unwrap_err();
        assert!(
            e.contains("corner_tag[1].id = 20") && e.contains("has that id already"),
            "{e}"
        );
        let line = TANK.replacen("x_m = 1.5\ny_m = 0.9", "x_m = 3.0\ny_m = 0.0", 1);
        let e = parse(&line).unwrap_err();
        assert!(e.contains("lie on a line"), "{e}");
        let low = TANK.replacen("height_m = 1.5", "height_m = 0.01", 1);
        let e = parse(&low).unwrap_err();
        assert!(e.contains("camera.height_m = 0.01"), "{e}");
    }
}
