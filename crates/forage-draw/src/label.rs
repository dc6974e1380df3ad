//! The caption in a picture's top-left corner: text in the embedded DejaVu Sans
//! on a translucent white box.
//!
//! Drawn with ab_glyph directly, the way plotters' bitmap backend draws it (the
//! root crate drew it with plotters before; its test `label_is_plotters_label`
//! checks the two agree pixel for pixel), so the Python package draws the same
//! frames as `forage render` without linking plotters.
use ab_glyph::{Font, FontRef, ScaleFont};

use crate::image::RgbImage;

/// DejaVu Sans, embedded so that pictures need no system fonts at run time.
pub static FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

/// The embedded font, parsed.
fn font() -> FontRef<'static> {
    // The font is compiled in and known to parse; a failure is a build defect.
    FontRef::try_from_slice(FONT).expect("the embedded DejaVu Sans parses")
}

/// Width and height (px) of `text` at `size` px, as plotters' ab_glyph backend
/// estimates them: the advances and kerning summed, and size / 1.24 for the height.
fn text_size(font: &FontRef<'static>, size: f64, text: &str) -> (i32, i32) {
    let pixel_per_em = size / 1.24;
    let font = font.as_scaled(size as f32);
    let mut x_pixels = 0f32;
    let mut prev = None;
    for c in text.chars() {
        let glyph_id = font.glyph_id(c);
        x_pixels += font.h_advance(glyph_id);
        if let Some(pc) = prev {
            x_pixels += font.kern(pc, glyph_id);
        }
        prev = Some(glyph_id);
    }
    (x_pixels as i32, pixel_per_em as i32)
}

/// Blend one channel towards `new` by `a`/256 (plotters' per-pixel blend).
fn blend(prev: &mut u8, new: u8, a: u64) {
    if new > *prev {
        *prev += (u64::from(new - *prev) * a / 256) as u8
    } else {
        *prev -= (u64::from(*prev - new) * a / 256) as u8
    }
}

/// Fill the rectangle [x0, x1) × [y0, y1) (clipped) with `rgb` at opacity `alpha`
/// (< 1), with plotters' arithmetic: its bitmap backend blends whole runs of 8
/// pixels as `(d·(256 − a) + c·a) >> 8` and the rest of each row with [`blend`].
fn blend_rect(
    img: &mut RgbImage,
    (x0, y0): (i32, i32),
    (x1, y1): (i32, i32),
    rgb: [u8; 3],
    alpha: f64,
) {
    let (w, h) = (img.width as i32, img.height as i32);
    let alpha = alpha.clamp(0.0, 1.0);
    if alpha == 0.0 {
        return;
    }
    let (x0, y0, x1, y1) = (
        x0.min(x1).max(0),
        y0.min(y1).max(0),
        x0.max(x1).min(w),
        y0.max(y1).min(h),
    );
    if x0 >= x1 || y0 >= y1 {
        return;
    }
    let a = (256.0 * alpha).floor() as u64;
    for y in y0..y1 {
        let start = (y * w + x0) as usize * 3;
        let count = (x1 - x0) as usize;
        let runs = (count - 1) / 8 * 8;
        let row = &mut img.data[start..start + count * 3];
        for (i, d) in row.iter_mut().enumerate() {
            let c = rgb[i % 3];
            if i < runs * 3 {
                *d = ((u64::from(*d) * (256 - a) + u64::from(c) * a) >> 8) as u8;
            } else {
                blend(d, c, a);
            }
        }
    }
}

/// Set or blend one pixel of colour `rgb` at opacity `alpha` (plotters' `draw_pixel`).
fn draw_pixel(img: &mut RgbImage, (x, y): (i32, i32), rgb: [u8; 3], alpha: f64) {
    if x < 0 || y < 0 || x as u32 >= img.width || y as u32 >= img.height {
        return;
    }
    let base = (y as usize * img.width as usize + x as usize) * 3;
    let px = &mut img.data[base..base + 3];
    if alpha >= 1.0 - 1.0 / 256.0 {
        px.copy_from_slice(&rgb);
    } else if alpha > 0.0 {
        let a = (alpha * 256.0).floor() as u64;
        for (d, c) in px.iter_mut().zip(rgb) {
            blend(d, c, a);
        }
    }
}

/// Draw `text` in black with its top-left corner at `pos`, glyph by glyph as
/// plotters' ab_glyph backend places them (kerning, advance, and each glyph's
/// top at `size / 2 + its pixel bounds' top`).
fn draw_text(img: &mut RgbImage, font: &FontRef<'static>, size: f64, text: &str, pos: (i32, i32)) {
    let font = font.as_scaled(size as f32);
    let mut x_shift = 0f32;
    let mut prev = None;
    for c in text.chars() {
        if let Some(pc) = prev {
            x_shift += font.kern(font.glyph_id(pc), font.glyph_id(c));
        }
        prev = Some(c);
        let glyph = font.scaled_glyph(c);
        if let Some(q) = font.outline_glyph(glyph) {
            let rect = q.px_bounds();
            let y_shift = ((size as f32) / 2.0 + rect.min.y) as i32;
            let x_shift = x_shift as i32;
            let mut buf = vec![];
            q.draw(|x, y, c| buf.push((x, y, c)));
            for (x, y, c) in buf {
                let p = (pos.0 + x as i32 + x_shift, pos.1 + y as i32 + y_shift);
                draw_pixel(img, p, [0, 0, 0], c as f64);
            }
        }
        x_shift += font.h_advance(font.glyph_id(c));
    }
}

/// Draw `text` in the top-left corner of an image at `font_px`, on a translucent
/// white box.
pub fn draw_label(img: &mut RgbImage, text: &str, font_px: f64) {
    let font = font();
    let (tw, th) = text_size(&font, font_px, text);
    let pad = (font_px * 0.3).round() as i32;
    let (x0, y0) = ((font_px * 0.6) as i32, (font_px * 0.6) as i32);
    blend_rect(
        img,
        (x0 - pad, y0 - pad),
        (x0 + tw + pad, y0 + th + pad),
        [255, 255, 255],
        0.8,
    );
    draw_text(img, &font, font_px, text, (x0, y0));
}
