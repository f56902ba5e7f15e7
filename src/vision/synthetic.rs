//! The synthetic camera: the simulated fish seen from above, rendered from the simulator's true
//! pose through a real camera model (a pinhole with radial distortion, at a height above the
//! tank), so that everything downstream (detection, the floor's calibration, the parallax of the
//! markers above it, the pose) meets what a real camera gives it, against a known truth.
//!
//! The scene: the tank's floor (with its calibration tags), the fish's three links as flat bars
//! on its back at the markers' height, and the fish's two AprilTags on them (drawn from the
//! reference library's own tag images). Then what a real camera adds: noise, blur, JPEG
//! compression, and on chosen frames glare or something in the way.

use super::camera::Camera;
use super::frame::Frame;
use super::tags::{TagImage, tag36h11};
use crate::config::FishMarkers;
use crate::config::tank_file::CornerTag;
use nalgebra::{Vector2, Vector3};
use rand::{Rng, SeedableRng};
use rayon::prelude::*;

/// Grey levels of the scene.
const FLOOR: f64 = 175.0;
const BODY: f64 = 70.0;
const TAG_WHITE: f64 = 240.0;
const TAG_BLACK: f64 = 22.0;

/// Sub-samples a side for a pixel where a tag may be (edges the detector measures to a fraction
/// of a pixel), and elsewhere.
const TAG_SUBSAMPLES: usize = 4;

/// The fish's links as the camera sees them: each link's centre on the floor plane and its
/// angle, counter-clockwise from `+X`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FishTruth {
    pub centres_m: [Vector2<f64>; 3],
    pub angles_rad: [f64; 3],
}

impl FishTruth {
    /// The links of a simulated chain, its frame moved by `origin_m` and turned by `yaw_rad`
    /// into the tank's.
    pub fn from_chain(
        chain: &crate::model::kinematics::Chain,
        origin_m: Vector2<f64>,
        yaw_rad: f64,
    ) -> Self {
        let (s, c) = yaw_rad.sin_cos();
        let turn = |v: Vector2<f64>| Vector2::new(c * v.x - s * v.y, s * v.x + c * v.y);
        let centres_m = [0, 1, 2].map(|i| origin_m + turn(chain.head_m + chain.links[i].centre_m));
        let angles_rad = [0, 1, 2].map(|i| chain.links[i].angle_rad + yaw_rad);
        Self {
            centres_m,
            angles_rad,
        }
    }

    fn axes(&self, i: usize) -> (Vector2<f64>, Vector2<f64>) {
        let (s, c) = self.angles_rad[i].sin_cos();
        (Vector2::new(c, s), Vector2::new(-s, c))
    }

    /// Where a tag `offset_m` along link `i` from its centre is, and the link's axes.
    pub fn tag_on(&self, i: usize, offset_m: f64) -> (Vector2<f64>, Vector2<f64>, Vector2<f64>) {
        let (fwd, left) = self.axes(i);
        (self.centres_m[i] + fwd * offset_m, fwd, left)
    }
}

/// What spoils a frame, for a test of how the tracker copes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Disturbance {
    /// A bright reflection (saturating) around a point of the fish's back.
    Glare {
        centre_m: Vector2<f64>,
        radius_m: f64,
    },
    /// Something dark in the way (a hand, a net, a shadow) over a point of it.
    Occlusion {
        centre_m: Vector2<f64>,
        radius_m: f64,
    },
}

/// The camera's faults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Effects {
    /// Gaussian noise, in grey levels.
    pub noise_sigma: f64,
    /// Gaussian blur, its sigma in pixels (0: none).
    pub blur_px: f64,
    /// JPEG compression at this quality (1 to 100), or none.
    pub jpeg_quality: Option<u8>,
    /// The noise's seed (each frame's noise from it and the frame's number).
    pub seed: u64,
}

impl Effects {
    /// None of them.
    pub fn none() -> Self {
        Self {
            noise_sigma: 0.0,
            blur_px: 0.0,
            jpeg_quality: None,
            seed: 0,
        }
    }
}

/// One of the fish's tags where it is: its image, its centre, its `u` and `v` axes.
type FishTag<'a> = (&'a TagImage, Vector2<f64>, Vector2<f64>, Vector2<f64>);

/// A rectangle of pixels: `x0, y0, x1, y1` (the ends excluded).
type PixelBox = (usize, usize, usize, usize);

/// A tag placed in the scene.
struct PlacedTag {
    image: TagImage,
    centre_m: Vector2<f64>,
    /// The tag's `u` (right) and `v` (up) axes on its plane.
    u: Vector2<f64>,
    v: Vector2<f64>,
    size_m: f64,
}

impl PlacedTag {
    fn grey_at(&self, p: Vector2<f64>) -> Option<f64> {
        let d = p - self.centre_m;
        let white = self
            .image
            .white_at(d.dot(&self.u) / self.size_m, d.dot(&self.v) / self.size_m)?;
        Some(if white { TAG_WHITE } else { TAG_BLACK })
    }
}

/// The synthetic camera over a tank.
pub struct SyntheticCamera {
    pub camera: Camera,
    pub width: usize,
    pub height: usize,
    /// The fish's back (and its markers) above the floor, m.
    pub marker_height_m: f64,
    pub markers: FishMarkers,
    /// The links' lengths and widths seen from above, m.
    pub link_lengths_m: [f64; 3],
    pub link_widths_m: [f64; 3],
    pub effects: Effects,
    head_tag: TagImage,
    tail_tag: TagImage,
    /// The floor and its tags, rendered once.
    background: Vec<u8>,
    /// The same with the camera's blur and noise, for live frames.
    finished_background: std::sync::OnceLock<Vec<u8>>,
}

impl SyntheticCamera {
    /// A camera of `width` x `height` pixels over a floor with `floor_tags`, looking at a fish
    /// of these links and markers.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        camera: Camera,
        width: usize,
        height: usize,
        floor_tags: &[CornerTag],
        marker_height_m: f64,
        markers: FishMarkers,
        link_lengths_m: [f64; 3],
        link_widths_m: [f64; 3],
        effects: Effects,
    ) -> Option<Self> {
        let tags: Vec<PlacedTag> = floor_tags
            .iter()
            .map(|t| {
                Some(PlacedTag {
                    image: tag36h11(t.id)?,
                    centre_m: Vector2::new(t.x_m, t.y_m),
                    u: Vector2::new(1.0, 0.0),
                    v: Vector2::new(0.0, 1.0),
                    size_m: t.size_m,
                })
            })
            .collect::<Option<_>>()?;
        let mut cam = Self {
            camera,
            width,
            height,
            marker_height_m,
            markers,
            link_lengths_m,
            link_widths_m,
            effects,
            head_tag: tag36h11(markers.head_tag)?,
            tail_tag: tag36h11(markers.tail_tag)?,
            background: vec![],
            finished_background: std::sync::OnceLock::new(),
        };
        cam.background = cam.render_background(&tags);
        Some(cam)
    }

    /// The point of the plane at `z_m` seen through the sub-pixel `(x, y)`.
    fn ray_to(&self, x: f64, y: f64, z_m: f64) -> Option<Vector2<f64>> {
        self.camera.on_plane(Vector2::new(x, y), z_m)
    }

    fn render_background(&self, tags: &[PlacedTag]) -> Vec<u8> {
        let (w, h) = (self.width, self.height);
        let n = 3usize;
        let mut out = vec![0u8; w * h];
        out.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
            for (x, px) in row.iter_mut().enumerate() {
                // Tags on the floor need sub-pixel edges; the plain floor does not.
                let centre = self.ray_to(x as f64 + 0.5, y as f64 + 0.5, 0.0);
                let near_tag =
                    centre.is_some_and(|p| tags.iter().any(|t| (p - t.centre_m).norm() < t.size_m));
                let samples = if near_tag { n } else { 1 };
                let mut sum = 0.0;
                for sy in 0..samples {
                    for sx in 0..samples {
                        let fx = x as f64 + (sx as f64 + 0.5) / samples as f64;
                        let fy = y as f64 + (sy as f64 + 0.5) / samples as f64;
                        sum += match self.ray_to(fx, fy, 0.0) {
                            Some(p) => tags
                                .iter()
                                .find_map(|t| t.grey_at(p))
                                .unwrap_or_else(|| floor_grey(p)),
                            None => 0.0,
                        };
                    }
                }
                *px = (sum / (samples * samples) as f64).round().clamp(0.0, 255.0) as u8;
            }
        });
        out
    }

    /// The fish's two tags in the scene.
    fn fish_tags<'a>(&'a self, truth: &FishTruth) -> [FishTag<'a>; 2] {
        let (hc, hu, hv) = truth.tag_on(0, self.markers.head_tag_offset_m);
        let (tc, tu, tv) = truth.tag_on(2, self.markers.tail_tag_offset_m);
        [(&self.head_tag, hc, hu, hv), (&self.tail_tag, tc, tu, tv)]
    }

    /// What the ray through `(x, y)` sees of the fish (at its back's height), if anything.
    fn fish_grey(&self, truth: &FishTruth, x: f64, y: f64) -> Option<f64> {
        let p = self.ray_to(x, y, self.marker_height_m)?;
        for (image, c, u, v) in self.fish_tags(truth) {
            let d = p - c;
            let size = self.markers.tag_size_m;
            if let Some(white) = image.white_at(d.dot(&u) / size, d.dot(&v) / size) {
                return Some(if white { TAG_WHITE } else { TAG_BLACK });
            }
        }
        for i in 0..3 {
            let (fwd, left) = truth.axes(i);
            let d = p - truth.centres_m[i];
            if d.dot(&fwd).abs() <= self.link_lengths_m[i] / 2.0
                && d.dot(&left).abs() <= self.link_widths_m[i] / 2.0
            {
                return Some(BODY);
            }
        }
        None
    }

    /// The pixel box (`x0, y0, x1, y1`) where the fish may be, and the boxes of its tags.
    fn boxes(&self, truth: &FishTruth) -> (PixelBox, Vec<PixelBox>) {
        let h = self.marker_height_m;
        let to_px = |p: Vector2<f64>| self.camera.project(Vector3::new(p.x, p.y, h));
        let bbox = |points: &[Vector2<f64>]| {
            let (mut lo, mut hi) = (Vector2::repeat(f64::MAX), Vector2::repeat(f64::MIN));
            for p in points.iter().filter_map(|p| to_px(*p)) {
                lo = lo.inf(&p);
                hi = hi.sup(&p);
            }
            let clip = |v: f64, max: usize| (v.max(0.0) as usize).min(max);
            (
                clip(lo.x - 2.0, self.width),
                clip(lo.y - 2.0, self.height),
                clip(hi.x + 3.0, self.width),
                clip(hi.y + 3.0, self.height),
            )
        };
        let mut corners = vec![];
        for i in 0..3 {
            let (fwd, left) = truth.axes(i);
            for (a, b) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
                corners.push(
                    truth.centres_m[i]
                        + fwd * (a * self.link_lengths_m[i] / 2.0)
                        + left * (b * self.link_widths_m[i] / 2.0),
                );
            }
        }
        let half = self.markers.tag_size_m * 0.5 * 10.0 / 8.0 * std::f64::consts::SQRT_2;
        let tags = self
            .fish_tags(truth)
            .iter()
            .map(|(_, c, _, _)| {
                bbox(&[
                    c + Vector2::new(half, half),
                    c + Vector2::new(-half, half),
                    c + Vector2::new(half, -half),
                    c + Vector2::new(-half, -half),
                ])
            })
            .collect();
        let all: Vec<Vector2<f64>> = corners.into_iter().collect();
        (bbox(&all), tags)
    }

    /// The frame of the fish at `truth`, at `time_s`, number `index`, with `disturbance`: the
    /// camera's faults over the whole frame, as a test of accuracy needs them.
    pub fn render(
        &self,
        truth: &FishTruth,
        disturbance: Option<Disturbance>,
        time_s: f64,
        index: u64,
    ) -> Frame {
        let (w, hgt) = (self.width, self.height);
        let mut grey: Vec<f64> = self.background.iter().map(|&v| f64::from(v)).collect();
        let (body, tags) = self.boxes(truth);
        self.paint_fish(&mut grey, (0, 0, w, hgt), body, &tags, truth);
        if let Some(d) = disturbance {
            self.disturb(&mut grey, d);
        }
        let mut pixels = self.finish(grey, w, hgt, index);
        if let Some(q) = self.effects.jpeg_quality {
            pixels = jpeg_round_trip(&pixels, w, hgt, q).unwrap_or(pixels);
        }
        Frame {
            width: w,
            height: hgt,
            pixels,
            time_s,
            index,
        }
    }

    /// The frame of the fish at `truth` for a live dry run, fast enough for a camera's rate:
    /// the floor finished once (its blur and noise drawn when the camera is made), and only the
    /// fish's box (widened by the blur) drawn, blurred and noised for each frame. No JPEG
    /// compression: it is a whole-frame cost, and the accuracy tests have it.
    pub fn render_live(&self, truth: &FishTruth, time_s: f64, index: u64) -> Frame {
        let (w, hgt) = (self.width, self.height);
        let mut pixels = self.finished_background().to_vec();
        let (body, tags) = self.boxes(truth);
        let pad = (3.0 * self.effects.blur_px).ceil() as usize + 1;
        let region = (
            body.0.saturating_sub(pad),
            body.1.saturating_sub(pad),
            (body.2 + pad).min(w),
            (body.3 + pad).min(hgt),
        );
        let (rx0, ry0, rx1, ry1) = region;
        if rx1 > rx0 && ry1 > ry0 {
            let rw = rx1 - rx0;
            let mut grey: Vec<f64> = (ry0..ry1)
                .flat_map(|y| self.background[y * w + rx0..y * w + rx1].iter())
                .map(|&v| f64::from(v))
                .collect();
            self.paint_fish(&mut grey, region, body, &tags, truth);
            let finished = self.finish(grey, rw, ry1 - ry0, index);
            for (row, line) in finished.chunks(rw).enumerate() {
                let y = ry0 + row;
                pixels[y * w + rx0..y * w + rx1].copy_from_slice(line);
            }
        }
        Frame {
            width: w,
            height: hgt,
            pixels,
            time_s,
            index,
        }
    }

    /// The floor with the camera's blur and noise, once.
    fn finished_background(&self) -> &[u8] {
        self.finished_background.get_or_init(|| {
            let grey: Vec<f64> = self.background.iter().map(|&v| f64::from(v)).collect();
            self.finish(grey, self.width, self.height, u64::MAX)
        })
    }

    /// Draws the fish (its `body` box, sub-sampled finer in its `tags`' boxes, all in frame
    /// pixels) into `grey`, the frame's `region` (`x0, y0, x1, y1`).
    fn paint_fish(
        &self,
        grey: &mut [f64],
        region: PixelBox,
        body: PixelBox,
        tags: &[PixelBox],
        truth: &FishTruth,
    ) {
        let (rx0, ry0, rx1, ry1) = region;
        let rw = rx1 - rx0;
        let in_tag = |x: usize, y: usize| {
            tags.iter()
                .any(|&(x0, y0, x1, y1)| x >= x0 && x < x1 && y >= y0 && y < y1)
        };
        let x0 = body.0.max(rx0);
        let x1 = body.2.min(rx1);
        let y0 = body.1.max(ry0);
        let y1 = body.3.min(ry1);
        if x1 <= x0 || y1 <= y0 {
            return;
        }
        grey[(y0 - ry0) * rw..(y1 - ry0) * rw]
            .par_chunks_mut(rw)
            .enumerate()
            .for_each(|(row, line)| {
                let y = y0 + row;
                for x in x0..x1 {
                    let n = if in_tag(x, y) { TAG_SUBSAMPLES } else { 1 };
                    let mut sum = 0.0;
                    let mut seen = 0usize;
                    for sy in 0..n {
                        for sx in 0..n {
                            let fx = x as f64 + (sx as f64 + 0.5) / n as f64;
                            let fy = y as f64 + (sy as f64 + 0.5) / n as f64;
                            if let Some(g) = self.fish_grey(truth, fx, fy) {
                                sum += g;
                                seen += 1;
                            }
                        }
                    }
                    if seen > 0 {
                        let covered = seen as f64 / (n * n) as f64;
                        let px = &mut line[x - rx0];
                        *px = *px * (1.0 - covered) + sum / (n * n) as f64;
                    }
                }
            });
    }

    fn disturb(&self, grey: &mut [f64], d: Disturbance) {
        let (centre, radius, add, level) = match d {
            Disturbance::Glare { centre_m, radius_m } => (centre_m, radius_m, true, 255.0),
            Disturbance::Occlusion { centre_m, radius_m } => (centre_m, radius_m, false, 45.0),
        };
        let h = self.marker_height_m;
        let Some(c) = self.camera.project(Vector3::new(centre.x, centre.y, h)) else {
            return;
        };
        let Some(edge) = self
            .camera
            .project(Vector3::new(centre.x + radius, centre.y, h))
        else {
            return;
        };
        let r = (edge - c).norm();
        let (x0, x1) = (
            (c.x - 2.0 * r).max(0.0) as usize,
            ((c.x + 2.0 * r) as usize).min(self.width),
        );
        let (y0, y1) = (
            (c.y - 2.0 * r).max(0.0) as usize,
            ((c.y + 2.0 * r) as usize).min(self.height),
        );
        for y in y0..y1 {
            for x in x0..x1 {
                let d2 = (x as f64 + 0.5 - c.x).powi(2) + (y as f64 + 0.5 - c.y).powi(2);
                let g = &mut grey[y * self.width + x];
                if add {
                    // A specular highlight: near white in its middle, fading out.
                    let k = (-d2 / (r * r)).exp();
                    *g = *g + (level - *g) * k.min(1.0) * 1.3;
                } else if d2 <= r * r {
                    *g = level;
                }
            }
        }
    }

    /// Blur, noise, and the 8 bits of the sensor, over an image `w` x `h`.
    fn finish(&self, mut grey: Vec<f64>, w: usize, h: usize, index: u64) -> Vec<u8> {
        if self.effects.blur_px > 0.0 {
            grey = gaussian_blur(&grey, w, h, self.effects.blur_px);
        }
        let sigma = self.effects.noise_sigma;
        let seed = self.effects.seed ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15);
        grey.par_chunks(w)
            .enumerate()
            .flat_map_iter(|(y, row)| {
                let mut rng = rand::rngs::StdRng::seed_from_u64(seed ^ (y as u64) << 20);
                row.iter()
                    .map(move |&g| {
                        let n = if sigma > 0.0 {
                            // Box-Muller.
                            let (u1, u2): (f64, f64) =
                                (rng.random::<f64>().max(1e-12), rng.random());
                            sigma * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
                        } else {
                            0.0
                        };
                        (g + n).round().clamp(0.0, 255.0) as u8
                    })
                    .collect::<Vec<u8>>()
            })
            .collect()
    }
}

/// The floor's grey at a point: even, with a faint wide pattern (a floor is never flat grey).
fn floor_grey(p: Vector2<f64>) -> f64 {
    FLOOR + 6.0 * (p.x * 7.0).sin() * (p.y * 5.0).cos()
}

/// A separable Gaussian blur of `sigma_px`.
pub fn gaussian_blur(grey: &[f64], w: usize, h: usize, sigma_px: f64) -> Vec<f64> {
    let radius = (3.0 * sigma_px).ceil() as isize;
    let kernel: Vec<f64> = (-radius..=radius)
        .map(|i| (-(i * i) as f64 / (2.0 * sigma_px * sigma_px)).exp())
        .collect();
    let total: f64 = kernel.iter().sum();
    let kernel: Vec<f64> = kernel.iter().map(|k| k / total).collect();
    let mut rows = vec![0.0; w * h];
    rows.par_chunks_mut(w).enumerate().for_each(|(y, out)| {
        let line = &grey[y * w..(y + 1) * w];
        for (x, o) in out.iter_mut().enumerate() {
            let mut acc = 0.0;
            for (k, c) in kernel.iter().enumerate() {
                let xi = (x as isize + k as isize - radius).clamp(0, w as isize - 1) as usize;
                acc += c * line[xi];
            }
            *o = acc;
        }
    });
    let mut out = vec![0.0; w * h];
    out.par_chunks_mut(w).enumerate().for_each(|(y, line)| {
        for (x, o) in line.iter_mut().enumerate() {
            let mut acc = 0.0;
            for (k, c) in kernel.iter().enumerate() {
                let yi = (y as isize + k as isize - radius).clamp(0, h as isize - 1) as usize;
                acc += c * rows[yi * w + x];
            }
            *o = acc;
        }
    });
    out
}

/// The frame as a JPEG of `quality` would give it back.
pub fn jpeg_round_trip(pixels: &[u8], w: usize, h: usize, quality: u8) -> Option<Vec<u8>> {
    let mut encoded = vec![];
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut encoded, quality.clamp(1, 100))
        .encode(pixels, w as u32, h as u32, image::ExtendedColorType::L8)
        .ok()?;
    let decoded = image::load_from_memory_with_format(&encoded, image::ImageFormat::Jpeg).ok()?;
    Some(decoded.to_luma8().into_raw())
}
