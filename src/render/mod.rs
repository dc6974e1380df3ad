//! Pictures: top-down scenes, animations, charts and membership-function plots.
pub mod anim;
pub mod charts;
pub mod episode;
pub mod formation;
pub mod html;
pub mod io;
pub mod membership;
pub mod potential;
pub mod scene;
pub mod training;

/// DejaVu Sans, embedded so that charts need no system fonts (fontconfig) at
/// run time: forage-draw's copy, which the scene captions use.
static FONT: &[u8] = forage_draw::label::FONT;

/// Register the embedded font with plotters as "sans-serif"; call before drawing text.
pub fn register_fonts() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // The font is compiled in and known to parse; a failure here is a build defect.
        let _ =
            plotters::style::register_font("sans-serif", plotters::style::FontStyle::Normal, FONT);
    });
}
