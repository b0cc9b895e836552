//! The corpus of broken model files in tests/broken/: each must be rejected by the generator, without a panic,
//! with exactly the message listed in tests/broken/expected.txt (file:line:column: what is
//! wrong), which is what a user sees.

use std::path::PathBuf;

fn corpus() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../tests/broken")
}

#[test]
fn every_broken_model_gets_its_message() {
    let expected = std::fs::read_to_string(corpus().join("expected.txt")).unwrap();
    let mut files: Vec<String> = std::fs::read_dir(corpus())
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    files.sort();
    let mut listed = 0;
    let mut mismatches = Vec::new();
    for file in &files {
        let path = format!("tests/broken/{file}");
        // Read and generated as `cargo xtask gen` does, so the checks of the derived equations
        // (a coordinate without inertia, an overflow once folded) are in the corpus too.
        let generated = codegen::model::read_source(&corpus().join(file), &path)
            .map_err(codegen::Error::from)
            .and_then(|text| codegen::generate_in(&text, &path, &corpus()));
        let message = match generated {
            Ok(_) => format!("{path}: accepted"),
            Err(e) => {
                let help = miette::Diagnostic::help(&e)
                    .map(|h| format!(" [help: {h}]"))
                    .unwrap_or_default();
                format!("{e}{help}")
            }
        };
        match expected
            .lines()
            .find(|l| l.starts_with(&format!("{path}:")))
        {
            Some(line) if line == message => listed += 1,
            Some(line) => mismatches.push(format!("expected {line}\n     got {message}")),
            None => mismatches.push(format!("not in expected.txt: {message}")),
        }
    }
    assert!(mismatches.is_empty(), "{}", mismatches.join("\n"));
    assert_eq!(
        listed,
        expected.lines().filter(|l| !l.is_empty()).count(),
        "expected.txt lists a file that is gone"
    );
    assert!(listed >= 25, "the corpus holds {listed} files");
}
