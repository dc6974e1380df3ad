//! The scenario TOML loader: no input panics; a rejected one names the file; an
//! accepted one builds a world and round-trips through TOML.
#![no_main]
use forage_env::config::Config;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match Config::from_toml_str(text, "fuzz.toml") {
        Err(e) => assert!(e.to_string().starts_with("fuzz.toml"), "{e}"),
        Ok(cfg) => {
            assert!(forage_env::sim::World::try_new(&cfg.world).is_ok());
            let again = Config::from_toml_str(&cfg.to_toml(), "written.toml")
                .unwrap_or_else(|e| panic!("written config does not read back: {e}"));
            assert_eq!(again, cfg);
        }
    }
});
