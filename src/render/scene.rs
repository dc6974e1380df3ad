//! Top-down pictures of a world: forage-draw's renderer ([`forage_draw::scene`],
//! re-exported whole), and the PNG files the commands write of it.
use anyhow::Result;
use std::path::Path;

pub use forage_draw::scene::*;

use super::io::PngImage;

/// PNG bytes of the scene, `width_px` wide, default options.
pub fn render_png(scene: &Scene, width_px: u32) -> Result<Vec<u8>> {
    render_rgb(scene, width_px, &SceneOptions::default())?.encode_png()
}

/// Write the scene as a PNG, `width_px` wide, default options, atomically
/// (temporary file, then rename).
pub fn save_png(scene: &Scene, path: &Path, width_px: u32) -> Result<()> {
    render_rgb(scene, width_px, &SceneOptions::default())?.save_png(path)
}

#[cfg(test)]
pub(crate) mod tests;
