//! The CSV `track import` writes: `frame, time_s`, then `NAME_x_m, NAME_y_m` for each point
//! along the midline, head first; a gap is an empty pair, never a zero. robofish's own reader
//! takes it back (`formats::robofish`).

use super::track::Track;

/// The track as CSV text.
pub fn to_csv(track: &Track) -> String {
    let mut out = String::from("frame,time_s");
    for n in &track.point_names {
        out.push_str(&format!(",{n}_x_m,{n}_y_m"));
    }
    out.push('\n');
    for f in &track.frames {
        out.push_str(&format!("{},{:.6}", f.frame, f.time_s));
        for p in &f.points_m {
            match p {
                Some([x, y]) => out.push_str(&format!(",{x:.6},{y:.6}")),
                None => out.push_str(",,"),
            }
        }
        out.push('\n');
    }
    out
}
