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

#[test]
fn a_lumped_inertia_no_rigid_body_has_is_taken_with_a_warning() {
    // Published arm data gives some links only the moment about their axis (the PUMA 560's
    // first link: Izz alone): no rigid body has it, and the equations are no less defined.
    let text = "name = \"lumped\"\ngravity = [0.0, 0.0, -9.81]\n\n[[arm]]\nname = \"arm\"\nmount = [0.0, 0.0, 0.0]\n\n[[arm.joint]]\nname = \"q\"\nkind = \"revolute\"\naxis = [0.0, 1.0, 0.0]\norigin = [0.0, 0.0, 0.0]\nlink = { mass = 2.0, com = [0.5, 0.0, 0.0], inertia = [[1.0, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.1]] }\n";
    let model = codegen::model::parse(text, "lumped.toml").unwrap();
    assert_eq!(
        model.warnings,
        [
            "lumped.toml:13:55: the principal moments [0.1, 0.1, 1.0] break the triangle inequality (0.1 + 0.1 < 1): no rigid body has this inertia; used as given"
        ]
    );
    // Not positive semi-definite stays an error.
    let negative = text.replace("[0.0, 0.1, 0.0]", "[0.0, -0.1, 0.0]");
    let e = codegen::model::parse(&negative, "lumped.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("not positive semi-definite"), "{e}");
}
