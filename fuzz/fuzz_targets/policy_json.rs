//! The policy JSON loader: no input panics; a rejected one names the file; an
//! accepted one gives a network that evaluates.
#![no_main]
use forage_policy::PolicyFile;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = std::path::Path::new("fuzz.json");
    match PolicyFile::from_json(text, path) {
        Err(e) => assert!(e.to_string().starts_with("fuzz.json"), "{e}"),
        Ok(p) => {
            let m = p.mlp().unwrap_or_else(|e| panic!("accepted, then {e}"));
            let mut x = vec![0.5; m.sizes()[0]];
            if let Some(n) = &p.obs_norm {
                let raw = x.clone();
                n.apply(&raw, &mut x);
            }
            let mut y = vec![0.0; *m.sizes().last().unwrap()];
            m.forward(&x, &mut y);
        }
    }
});
