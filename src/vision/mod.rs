//! The overhead camera (docs/camera.md): frames from a source, AprilTag markers found in them,
//! the image mapped to the tank's floor (with the markers' parallax corrected), and the fish's
//! pose from its two markers. The synthetic camera renders the simulated fish through the same
//! camera model, for dry runs and for every test.
//!
//! Beside the backends: the frame sources are its only I/O; the rest is pure.

pub mod anchor;
pub mod camera;
pub mod detect;
pub mod dry_run;
pub mod encode;
pub mod film;
pub mod floor;
pub mod frame;
pub mod homography;
pub mod image_file;
pub mod pose;
pub mod source;
pub mod speed;
pub mod synthetic;
pub mod tags;
pub mod tracker;

pub use frame::Frame;
pub use pose::{MeasuredPose, Measurement};
