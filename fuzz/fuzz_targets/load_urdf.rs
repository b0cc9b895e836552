//! Any bytes, as the URDF file of an arm: the loader must answer with a model or a located
//! error, never a panic (NaN and infinite masses, origins and axes included); whatever it
//! accepts must generate or fail with a located error.
#![no_main]

use libfuzzer_sys::fuzz_target;

const MODEL: &str = "name = \"fuzz\"\ngravity = [0.0, 0.0, -9.81]\n\n[[arm]]\nname = \"arm\"\nmount = [0.0, 0.0, 0.0]\nurdf = { file = \"arm.urdf\", base = \"base\", tip = \"tip\" }\n";

fuzz_target!(|data: &[u8]| {
    let dir = std::env::temp_dir().join(format!("fuzz-urdf-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    if std::fs::write(dir.join("arm.urdf"), data).is_ok() {
        match codegen::generate_in(MODEL, "fuzz.toml", &dir) {
            Ok(_) | Err(codegen::Error::Model(codegen::ModelError::Invalid(_))) => {}
            Err(e) => panic!("an error without a location: {e}"),
        }
    }
});
