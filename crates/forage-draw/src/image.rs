//! The RGB image every picture is drawn into, and the size check every renderer makes.
use anyhow::{bail, Result};

/// An 8-bit RGB image, row-major, top row first (what plotters' bitmap backend draws into, and what Python gets as an array).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RgbImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height * 3` bytes.
    pub data: Vec<u8>,
}

impl RgbImage {
    /// A `width × height` image filled with one colour.
    pub fn new(width: u32, height: u32, fill: [u8; 3]) -> RgbImage {
        let n = width as usize * height as usize;
        let mut data = Vec::with_capacity(n * 3);
        for _ in 0..n {
            data.extend_from_slice(&fill);
        }
        RgbImage {
            width,
            height,
            data,
        }
    }

    /// The image as RGBA with full opacity (for GIF frames).
    pub fn to_rgba(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.data.len() / 3 * 4);
        for p in self.data.chunks_exact(3) {
            out.extend_from_slice(&[p[0], p[1], p[2], 255]);
        }
        out
    }
}

/// Check picture dimensions up front so that a bad width is an error, not a panic deep in a backend.
pub fn check_size(width: u32, height: u32, what: &str) -> Result<()> {
    const MAX: u32 = 16_384;
    if width < 16 || height < 16 || width > MAX || height > MAX {
        bail!("{what}: picture size {width}×{height} px is outside 16..={MAX} px per side");
    }
    Ok(())
}
