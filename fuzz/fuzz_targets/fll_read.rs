//! The FLL reader: no input panics; an accepted engine writes back to text that
//! reads back the same, and a ready one evaluates.
#![no_main]
use forage_fuzzy::{fll, Engine};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match Engine::from_fll(text) {
        Err(e) => assert!(
            e.line >= 1 && e.column >= 1 && !e.message.is_empty(),
            "{e:?}"
        ),
        Ok(engine) => {
            let written = fll::write(&engine);
            let again = Engine::from_fll(&written)
                .unwrap_or_else(|e| panic!("written text does not read back: {e}\n{written}"));
            assert_eq!(again, engine, "round trip of\n{written}");
            if engine.check_ready().is_ok() {
                let mut s = engine.scratch();
                let mut y = vec![0.0; engine.n_outputs()];
                engine.process(&mut s, &vec![0.5; engine.n_inputs()], &mut y);
            }
        }
    }
});
