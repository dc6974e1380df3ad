//! The trace CSV reader (`forage render --from-trace`): no input panics; a
//! rejected one names its origin; an accepted one writes back to the same
//! text and draws its first and last instants (as `forage render` would).
#![no_main]
use forage_draw::episode::scene_at;
use forage_draw::scene::{render_rgb, SceneOptions};
use forage_env::episode::Trace;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match Trace::from_csv(text, "fuzz.csv") {
        Err(e) => assert!(e.to_string().starts_with("fuzz.csv"), "{e}"),
        Ok(t) => {
            let written = t.to_csv(0);
            let again = Trace::from_csv(&written, "written.csv")
                .unwrap_or_else(|e| panic!("a written trace does not read back: {e}"));
            assert_eq!(again.to_csv(0), written);
            for k in [0, t.worlds.len().saturating_sub(1)] {
                if k < t.worlds.len() {
                    // Too large a picture is an error, not an allocation.
                    let _ = render_rgb(&scene_at(&t, k, None), 64, &SceneOptions::default());
                }
            }
        }
    }
});
