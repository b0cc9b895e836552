//! Model names that the Rust side accepts but the C header, the Python package or the file
//! system cannot take are refused when the model is read, and two models of one workspace whose
//! C headers would declare one identifier are refused when they are generated.

use std::path::PathBuf;

/// A pendulum model named `name`, with `extra` top-level settings.
fn pendulum(name: &str, extra: &str) -> String {
    format!(
        "name = \"{name}\"\ngravity = [0.0, 0.0, -9.81]\n{extra}\n[[arm]]\nname = \"arm\"\nmount = [0.0, 0.0, 0.0]\n\n[[arm.joint]]\nname = \"q\"\nkind = \"revolute\"\naxis = [0.0, 1.0, 0.0]\norigin = [0.0, 0.0, 0.0]\nlink = {{ mass = 2.0, com = [0.6, 0.0, 0.0], inertia = [[0.01, 0.0, 0.0], [0.0, 0.12, 0.0], [0.0, 0.0, 0.12]] }}\n"
    )
}

#[test]
fn python_and_file_names_that_cannot_work_are_errors_at_the_name() {
    for (name, extra, message) in [
        ("lambda", "python = true", "is a Python keyword"),
        ("numpy", "python = true", "is the Python package `numpy`"),
        (
            "platform",
            "python = true",
            "is a module of Python's standard library",
        ),
    ] {
        let e = codegen::model::parse(&pendulum(name, extra), "m.toml")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("m.toml:1:8: "), "{e}");
        assert!(e.contains(message), "{e}");
        // Without the Python package the name is fine.
        codegen::model::parse(&pendulum(name, ""), "m.toml").unwrap();
    }
    let long = format!("arm_{}", "x".repeat(235));
    let e = codegen::model::parse(&pendulum(&long, "c_abi = true"), "m.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("is 239 characters long, more than 100"), "{e}");
}

/// A scratch workspace with `models/` holding the given model files.
fn workspace(name: &str, models: &[(&str, String)]) -> PathBuf {
    let root = std::env::temp_dir().join(format!("{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(root.join("models")).unwrap();
    for (file, text) in models {
        std::fs::write(root.join("models").join(file), text).unwrap();
    }
    root
}

#[test]
fn two_models_whose_headers_declare_one_identifier_are_refused() {
    // `arm`'s ARM_BASE_PARAMETERS (its base parameters) is `arm_base`'s too (its standard
    // parameters' count).
    let c = "c_abi = true\nregressor = true";
    let root = workspace(
        "c-clash",
        &[
            ("arm.toml", pendulum("arm", c)),
            ("arm_base.toml", pendulum("arm_base", c)),
        ],
    );
    let e = match codegen::workspace::expected_files(&root) {
        Ok(_) => panic!("the clash is refused"),
        Err(e) => e.to_string(),
    };
    let _ = std::fs::remove_dir_all(&root);
    assert!(e.starts_with("models/arm_base.toml:1:"), "{e}");
    assert!(
        e.contains("the C header of model `arm_base` declares `ARM_BASE_PARAMETERS`, which the header of model `arm` declares too"),
        "{e}"
    );
    // Without the regressor neither declares it.
    let root = workspace(
        "c-no-clash",
        &[
            ("arm.toml", pendulum("arm", "c_abi = true")),
            ("arm_base.toml", pendulum("arm_base", "c_abi = true")),
        ],
    );
    assert!(codegen::workspace::expected_files(&root).is_ok());
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn staged_files_take_their_places_together_or_not_at_all() {
    let root = workspace("staged", &[]);
    let first = root.join("crate/src/first.rs");
    // A file where the second one's folder would be: its folder cannot be made.
    std::fs::write(root.join("blocker"), "a file").unwrap();
    let second = root.join("blocker/second.rs");
    let mut staged = codegen::workspace::Staged::default();
    staged.stage(&first, "first").unwrap();
    assert!(staged.stage(&second, "second").is_err());
    drop(staged);
    assert!(
        !first.exists() && !root.join("crate").exists(),
        "nothing is left behind"
    );
    let mut staged = codegen::workspace::Staged::default();
    staged.stage(&first, "first").unwrap();
    assert!(!first.exists(), "not in place before the commit");
    staged.commit().unwrap();
    assert_eq!(std::fs::read_to_string(&first).unwrap(), "first");
    assert_eq!(
        codegen::workspace::files_under(&root.join("crate")),
        ["src/first.rs"]
    );
    let _ = std::fs::remove_dir_all(&root);
}
