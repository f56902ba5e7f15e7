//! The studies on a reduced grid: the shape of each result, not fixed numbers.

use robofish::model::Fish;
use robofish::recording::reader::RecordingData;
use robofish::study::runner::{PointMetrics, StudyResults};
use robofish::study::{Grid, StudyName, claims, output, run_studies};

fn curve(r: &StudyResults, table: &str, name_starts: &str) -> Vec<(f64, PointMetrics)> {
    let (_, rows) = r.tables.iter().find(|(n, _)| n == table).expect("table");
    rows.iter()
        .filter(|row| row.curve.starts_with(name_starts))
        .map(|row| (row.x, row.metrics.expect("every reduced-grid point runs")))
        .collect()
}

#[test]
fn every_study_on_a_reduced_grid_has_the_expected_shape() {
    let r = run_studies(
        &Fish::prototype(),
        &StudyName::ALL,
        &Grid::reduced(),
        &|_| {},
    )
    .expect("the prototype's studies run");

    // Speed grows with TBF below the servos' limit, at both wavelengths.
    for lambda in ["wavelength 1 m", "wavelength 2.5 m"] {
        let tbf = curve(&r, "tbf", lambda);
        assert_eq!(tbf.len(), 4);
        assert!(
            tbf[1].1.speed_m_s > tbf[0].1.speed_m_s && tbf[2].1.speed_m_s > tbf[1].1.speed_m_s,
            "{lambda}: {tbf:?}"
        );
    }
    // A longer wavelength swims slower at the same TBF (Lighthill: the wave must outrun the fish).
    let short = curve(&r, "tbf", "wavelength 1 m");
    let long = curve(&r, "tbf", "wavelength 2.5 m");
    assert!(short[1].1.speed_m_s > long[1].1.speed_m_s);

    // Speed grows with amplitude at small amplitudes.
    let amp = curve(&r, "amplitude", "wavelength 1 m");
    assert!(amp[1].1.speed_m_s > amp[0].1.speed_m_s, "{amp:?}");

    // At the TBF of peak speed, the shortest wavelength is fastest.
    let wl = curve(&r, "wavelength", "TBF");
    assert!(wl[0].1.speed_m_s > wl[2].1.speed_m_s, "{wl:?}");
    // Past 1.2 Hz at 0.1 BL the motors run out of torque: the reduced grid's peak is at 1.8 Hz,
    // and at 3 Hz the fish is slower again, the joints held at their torque limit.
    assert_eq!(r.peak_tbf_hz, Some(1.8));
    assert!(short[3].1.speed_m_s < short[2].1.speed_m_s, "{short:?}");
    assert!(short[3].1.torque_limited_share > 0.9, "{short:?}");
    assert_eq!(short[0].1.torque_limited_share, 0.0, "{short:?}");

    // Yaw is there and efficiencies are efficiencies.
    for (_, m) in curve(&r, "yaw", "wavelength") {
        assert!(m.yaw_amplitude_deg > 0.5 && m.yaw_amplitude_deg < 10.0);
    }
    for (_, m) in curve(&r, "efficiency", "wavelength") {
        assert!(m.lighthill_efficiency > 0.5 && m.lighthill_efficiency < 1.0);
        let froude = m.froude_efficiency.unwrap();
        assert!(froude > 0.0 && froude < 1.0);
    }

    // The Lighthill gait is ahead at the defaults, both toward the goal and over 30 s.
    let g = r.gaits.as_ref().unwrap();
    assert!(g.performance_index.unwrap() > 0.0);
    let (t_lh, t_sin) = (
        g.lighthill.time_to_arrive_s.unwrap(),
        g.sinusoid.time_to_arrive_s.unwrap(),
    );
    assert!(t_lh < t_sin, "arrived in {t_lh} s against {t_sin} s");

    // Every claim gets a verdict with its numbers.
    let claims = claims::evaluate(&r);
    assert_eq!(claims.len(), 7);
    assert!(claims.iter().all(|c| !c.evidence.is_empty()));

    // The files: a CSV per table, an SVG per plot, a readable recording.
    let dir = std::env::temp_dir().join(format!("robofish-study-{}", std::process::id()));
    let written = output::write_all(&r, &claims, &dir).unwrap();
    let csv = std::fs::read_to_string(dir.join("tbf.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 8, "header and 8 points");
    assert!(
        csv.lines()
            .next()
            .unwrap()
            .starts_with("curve,swept_frequency_hz,")
    );
    for svg in [
        "tbf",
        "amplitude",
        "yaw_vs_tbf",
        "speed_vs_yaw",
        "wavelength",
        "efficiency",
        "gaits_paths",
    ] {
        let text = std::fs::read_to_string(dir.join(format!("{svg}.svg"))).unwrap();
        assert!(
            text.starts_with("<svg") && text.contains("<polyline"),
            "{svg}.svg"
        );
    }
    let rec = RecordingData::read(&dir.join("study.rrd")).unwrap();
    assert!(
        rec.entities().contains("/study/tbf/curve_0"),
        "{:?}",
        rec.entities()
    );
    // Its start and its report, as in every recording.
    assert!(rec.entities().contains("/events"), "{:?}", rec.entities());
    assert!(
        rec.text_document("/report")
            .is_some_and(|r| r.contains("robofish study"))
    );
    assert!(written.len() >= 15);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn unknown_study_names_are_refused() {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_robofish"))
        .args(["study", "speedy"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("unknown study 'speedy'"));
}

/// A fish whose default gait no chord fit can follow (a fish built in code, past the fish
/// file's checks): the gaits study says which gait and which run failed, and why, rather than
/// panic.
#[test]
fn a_fish_whose_gait_cannot_be_swum_is_refused_by_the_gaits_study_with_the_reason() {
    let mut fish = Fish::prototype();
    fish.default_gait.tail_amplitude_bl = 0.25;
    fish.default_gait.wavelength_m = 0.3;
    let e = run_studies(&fish, &[StudyName::Gaits], &Grid::reduced(), &|_| {})
        .expect_err("a gait too steep to fit");
    let text = e.to_string();
    assert!(
        text.starts_with("the gaits study's lighthill gait, toward the goal:")
            || text.starts_with("the gaits study's sinusoid gait, toward the goal:"),
        "{text}"
    );
    assert!(text.contains("too steep"), "{text}");
}
