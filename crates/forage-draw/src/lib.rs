//! Top-down pictures of the foraging world, as RGB images in memory: the scene
//! renderer (`forage render`'s frames) and the picture of a recorded episode.
//! What the Python package needs to draw, without the command line's plotting,
//! PNG and GIF dependencies; the root crate writes these images to files.
//!
//! - [`image`]: the RGB image and the size check.
//! - [`scene`]: a [`scene::Scene`] (a world snapshot and its overlays) drawn with tiny-skia.
//! - [`label`]: the caption, in the embedded DejaVu Sans.
//! - [`episode`]: the scene of a recorded episode at one instant.
#![warn(missing_docs)]

pub mod episode;
pub mod image;
pub mod label;
pub mod scene;

pub use image::RgbImage;
