//! Image buffers (forage-draw's), PNG encoding and atomic file writes shared by every picture.
use anyhow::{bail, Context, Result};

pub use forage_draw::image::{check_size, RgbImage};

/// PNG output of an [`RgbImage`]: here and not in forage-draw, so the Python
/// package, which hands images over as arrays, links no PNG encoder.
pub trait PngImage {
    /// PNG bytes of this image.
    fn encode_png(&self) -> Result<Vec<u8>>;
    /// Write this image as a PNG, atomically.
    fn save_png(&self, path: &Path) -> Result<()>;
}

impl PngImage for RgbImage {
    fn encode_png(&self) -> Result<Vec<u8>> {
        encode_png(self.width, self.height, png::ColorType::Rgb, &self.data)
    }

    fn save_png(&self, path: &Path) -> Result<()> {
        write_atomic(path, &self.encode_png()?)
    }
}
use std::path::Path;

/// Encode raw 8-bit pixels (`Rgb` or `Rgba`) as PNG.
pub fn encode_png(width: u32, height: u32, color: png::ColorType, data: &[u8]) -> Result<Vec<u8>> {
    let channels = match color {
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        other => bail!("encode_png: unsupported colour type {other:?}"),
    };
    let expected = width as usize * height as usize * channels;
    if data.len() != expected {
        bail!(
            "encode_png: {} bytes of pixels for {width}×{height}×{channels} (expected {expected})",
            data.len()
        );
    }
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(color);
        enc.set_depth(png::BitDepth::Eight);
        // Pictures are small and written often (animations, sweeps): favour speed over size.
        enc.set_compression(png::Compression::Fast);
        let mut w = enc.write_header().context("encode_png: header")?;
        w.write_image_data(data).context("encode_png: pixels")?;
        w.finish().context("encode_png: finish")?;
    }
    Ok(out)
}

pub use crate::files::write_atomic;

#[cfg(test)]
mod tests;
