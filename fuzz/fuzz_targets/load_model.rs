//! Any bytes, as a model file: the loader must answer with a model or an error, never a panic;
//! whatever it accepts must generate or fail cleanly.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if codegen::model::parse(text, "fuzz.toml").is_ok() {
            match codegen::generate(text, "fuzz.toml") {
                Ok(_) | Err(codegen::Error::Model(codegen::ModelError::Invalid(_))) => {}
                Err(e) => panic!("an error without a location: {e}"),
            }
        }
    }
});
