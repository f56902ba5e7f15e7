//! The body wave measured from a track, against a fish whose wave is known exactly: points
//! along its body following `h = BL (c1 x + c2 x^2) sin(k s - w t)` while it swims at U, sampled
//! at 30 and 60 fps with 1 mm of noise. Each figure comes back within the bounds the tracking
//! issue sets; a short track says how well its frequency is known.

use robofish::tracks::kinematics::{KinematicsOptions, analyse};
use robofish::tracks::{Track, TrackFrame};
use std::f64::consts::PI;

/// A wave with known figures.
struct Wave {
    body_length_m: f64,
    frequency_hz: f64,
    wavelength_m: f64,
    c1: f64,
    c2: f64,
    speed_m_s: f64,
    heading_rad: f64,
}

const WAVE: Wave = Wave {
    body_length_m: 0.74,
    frequency_hz: 1.3,
    wavelength_m: 0.9,
    c1: 0.03,
    c2: 0.09,
    speed_m_s: 0.3,
    heading_rad: 0.6,
};

/// A deterministic normal deviate (Box-Muller over a xorshift).
struct Noise(u64);
impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform().max(1e-300), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * PI * v).cos()
    }
}

/// `points` points along the body, sampled at `fps` for `seconds` with `noise_m` of noise.
fn track(w: &Wave, points: usize, fps: f64, seconds: f64, noise_m: f64, seed: u64) -> Track {
    let mut noise = Noise(seed.max(1));
    let (e, n) = (
        [w.heading_rad.cos(), w.heading_rad.sin()],
        [-w.heading_rad.sin(), w.heading_rad.cos()],
    );
    let k = 2.0 * PI / w.wavelength_m;
    let omega = 2.0 * PI * w.frequency_hz;
    let frames = (seconds * fps) as usize;
    let s: Vec<f64> = (0..points)
        .map(|i| w.body_length_m * i as f64 / (points - 1) as f64)
        .collect();
    Track {
        point_names: (0..points).map(|i| format!("p{i}")).collect(),
        frames: (0..frames)
            .map(|f| {
                let t = 3.7 + f as f64 / fps;
                let nose = [0.5 + w.speed_m_s * t * e[0], 0.4 + w.speed_m_s * t * e[1]];
                TrackFrame {
                    frame: f as i64 + 100,
                    time_s: t,
                    points_m: s
                        .iter()
                        .map(|&s| {
                            let x = s / w.body_length_m;
                            let h = w.body_length_m
                                * (w.c1 * x + w.c2 * x * x)
                                * (k * s - omega * t).sin();
                            Some([
                                nose[0] - s * e[0] + h * n[0] + noise_m * noise.normal(),
                                nose[1] - s * e[1] + h * n[1] + noise_m * noise.normal(),
                            ])
                        })
                        .collect(),
                }
            })
            .collect(),
    }
}

fn within(what: &str, got: f64, want: f64, rel: f64) {
    assert!(
        (got - want).abs() <= rel * want.abs(),
        "{what}: {got} against {want} (more than {:.0} % off)",
        rel * 100.0
    );
}

#[test]
fn a_known_wave_comes_back_at_30_and_60_fps_with_a_millimetre_of_noise() {
    let w = &WAVE;
    for (fps, seed) in [(30.0, 1), (60.0, 2), (30.0, 3)] {
        let k = analyse(
            &track(w, 7, fps, 10.0, 0.001, seed),
            &KinematicsOptions {
                body_length_m: Some(w.body_length_m),
                ..KinematicsOptions::default()
            },
        )
        .unwrap();
        let tail = w.body_length_m * (w.c1 + w.c2);
        within("frequency", k.frequency_hz, w.frequency_hz, 0.01);
        within("tail amplitude", k.tail_amplitude_m, tail, 0.03);
        within("wavelength", k.wavelength_m.unwrap(), w.wavelength_m, 0.05);
        within("c1", k.c1, w.c1, 0.10);
        within("c2", k.c2, w.c2, 0.10);
        within("speed", k.speed_m_s, w.speed_m_s, 0.02);
        assert!(
            (k.direction_rad - w.heading_rad).abs() < 0.01,
            "{}",
            k.direction_rad
        );
        // The derived figures follow from those.
        let c = w.frequency_hz * w.wavelength_m;
        within(
            "Strouhal",
            k.strouhal().unwrap(),
            2.0 * w.frequency_hz * tail / w.speed_m_s,
            0.04,
        );
        within("slip", k.slip().unwrap(), w.speed_m_s / c, 0.06);
        within(
            "stride",
            k.stride_bl(),
            w.speed_m_s / (w.frequency_hz * w.body_length_m),
            0.03,
        );
        assert!(
            k.frequency_sigma_hz < 0.01 * w.frequency_hz,
            "{}",
            k.frequency_sigma_hz
        );
        assert!(k.warnings.is_empty(), "{:?}", k.warnings);
        eprintln!(
            "{fps} fps: f {:+.3} % (sigma {:.4} Hz), tail {:+.2} %, lambda {:+.2} %, c1 {:+.2} %, \
             c2 {:+.2} %, U {:+.2} %",
            100.0 * (k.frequency_hz / w.frequency_hz - 1.0),
            k.frequency_sigma_hz,
            100.0 * (k.tail_amplitude_m / tail - 1.0),
            100.0 * (k.wavelength_m.unwrap() / w.wavelength_m - 1.0),
            100.0 * (k.c1 / w.c1 - 1.0),
            100.0 * (k.c2 / w.c2 - 1.0),
            100.0 * (k.speed_m_s / w.speed_m_s - 1.0),
        );
    }
}

#[test]
fn a_short_track_gives_its_frequency_with_the_resolution_it_has() {
    // Five seconds at 0.5 Hz: two and a half beats.
    let w = Wave {
        frequency_hz: 0.5,
        ..WAVE
    };
    let k = analyse(
        &track(&w, 5, 30.0, 5.0, 0.001, 9),
        &KinematicsOptions::default(),
    )
    .unwrap();
    assert!(
        (k.frequency_resolution_hz - 0.2).abs() < 0.01,
        "{}",
        k.frequency_resolution_hz
    );
    assert!(k.beats < 3.0);
    assert!(
        k.warnings
            .iter()
            .any(|w| w.contains("tail beats in") && w.contains("(1/T)")),
        "{:?}",
        k.warnings
    );
    // The fit still lands within its stated resolution.
    assert!(
        (k.frequency_hz - 0.5).abs() < k.frequency_resolution_hz,
        "{}",
        k.frequency_hz
    );
}

#[test]
fn a_track_the_wave_cannot_come_from_is_refused_with_why() {
    let w = &WAVE;
    let two = track(w, 2, 30.0, 10.0, 0.0, 1);
    let e = analyse(&two, &KinematicsOptions::default()).unwrap_err();
    assert!(e.to_string().contains("three or more"), "{e}");
    let mut gappy = track(w, 5, 30.0, 10.0, 0.0, 1);
    for (i, f) in gappy.frames.iter_mut().enumerate() {
        if i % 20 != 0 {
            f.points_m[2] = None;
        }
    }
    let e = analyse(&gappy, &KinematicsOptions::default()).unwrap_err();
    assert!(
        e.to_string().contains("frames with every point tracked"),
        "{e}"
    );
    // A wave running tail to head is no travelling wave of a swimming fish.
    let backwards = Wave {
        wavelength_m: -0.9,
        ..WAVE
    };
    let k = analyse(
        &track(&backwards, 7, 30.0, 10.0, 0.0, 1),
        &KinematicsOptions::default(),
    )
    .unwrap();
    assert_eq!(k.wavelength_m, None);
    assert!(
        k.warnings.iter().any(|w| w.contains("does not lag")),
        "{:?}",
        k.warnings
    );
}

#[test]
fn each_tail_beat_gets_its_own_figures_and_a_frequency_that_follows_a_slow_change() {
    use robofish::tracks::kinematics::per_beat;
    // The known wave, its frequency 3 % higher in the track's second half (the phase kept
    // continuous): beats there must say so, and every beat keeps the wave's amplitude.
    let mut t = track(&WAVE, 7, 60.0, 20.0, 1e-3, 9);
    let t_mid = t.frames[t.frames.len() / 2].time_s;
    let k = 2.0 * PI / WAVE.wavelength_m;
    let omega = 2.0 * PI * WAVE.frequency_hz;
    let faster = 1.03;
    for f in &mut t.frames {
        if f.time_s <= t_mid {
            continue;
        }
        // The same body, its wave's phase advanced by the extra frequency since t_mid.
        let extra = omega * (faster - 1.0) * (f.time_s - t_mid);
        let (e, n) = (
            [WAVE.heading_rad.cos(), WAVE.heading_rad.sin()],
            [-WAVE.heading_rad.sin(), WAVE.heading_rad.cos()],
        );
        let points = f.points_m.len();
        for (i, p) in f.points_m.iter_mut().enumerate() {
            let s = WAVE.body_length_m * i as f64 / (points - 1) as f64;
            let x = s / WAVE.body_length_m;
            let envelope = WAVE.body_length_m * (WAVE.c1 * x + WAVE.c2 * x * x);
            let old = envelope * (k * s - omega * f.time_s).sin();
            let new = envelope * (k * s - omega * f.time_s - extra).sin();
            let q = p.as_mut().unwrap();
            q[0] += (new - old) * n[0];
            q[1] += (new - old) * n[1];
            let _ = e;
        }
    }
    let options = KinematicsOptions {
        body_length_m: Some(WAVE.body_length_m),
        ..KinematicsOptions::default()
    };
    let whole = analyse(&t, &options).unwrap();
    let beats = per_beat(&t, &options, &whole);
    assert!(beats.len() >= 24, "{} beats", beats.len());
    let tail_bl = WAVE.c1 + WAVE.c2;
    for b in &beats {
        within(
            "a beat's tail amplitude",
            b.tail_amplitude_bl,
            tail_bl,
            0.03,
        );
        within("a beat's speed", b.speed_m_s, WAVE.speed_m_s, 0.02);
        // Away from the change, each beat's frequency is the wave's there.
        let want = if b.window_s.1 < t_mid - 1.0 {
            WAVE.frequency_hz
        } else if b.window_s.0 > t_mid + 1.0 {
            WAVE.frequency_hz * faster
        } else {
            continue;
        };
        within("a beat's frequency", b.frequency_hz, want, 0.005);
    }
}
