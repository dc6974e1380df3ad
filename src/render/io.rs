//! Image buffers, PNG encoding and atomic file writes shared by every picture.
use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};

/// An 8-bit RGB image, row-major, top row first (what plotters' bitmap backend draws into).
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

    /// PNG bytes of this image.
    pub fn encode_png(&self) -> Result<Vec<u8>> {
        encode_png(self.width, self.height, png::ColorType::Rgb, &self.data)
    }

    /// Write this image as a PNG, atomically.
    pub fn save_png(&self, path: &Path) -> Result<()> {
        write_atomic(path, &self.encode_png()?)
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

/// Write `bytes` to `path` atomically ([`crate::policy::write_atomic`]: a
/// temporary file in the same folder, flushed, then renamed over the target),
/// creating missing parent folders; errors name the file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    std::fs::create_dir_all(&dir)
        .with_context(|| format!("cannot create folder {}", dir.display()))?;
    crate::policy::write_atomic(path, bytes)
        .with_context(|| format!("cannot write {}", path.display()))
}

#[cfg(test)]
mod tests;
