//! Random mutations of valid model files never panic the loader: every input is either a model
//! or an error with a location inside the file.

use proptest::prelude::*;

const MODELS: [&str; 3] = [
    include_str!("../../models/two_puma.toml"),
    include_str!("../../models/cart_pole.toml"),
    include_str!("../../models/double_pendulum.toml"),
];

/// One edit of a model's text.
#[derive(Clone, Debug)]
enum Edit {
    /// Delete the byte range `[at, at + len)`.
    Delete { at: usize, len: usize },
    /// Insert a fragment at `at`.
    Insert { at: usize, fragment: &'static str },
    /// Replace a number-looking word at `at` with another value.
    Number { at: usize, value: &'static str },
    /// Drop line `line`.
    DropLine { line: usize },
    /// Duplicate line `line`.
    DuplicateLine { line: usize },
}

const FRAGMENTS: [&str; 12] = [
    "[",
    "]",
    "{",
    "}",
    "=",
    "\"",
    ",",
    "\n",
    "[[arm]]\n",
    "nan",
    "x = 1\n",
    "#",
];
const NUMBERS: [&str; 10] = [
    "0", "-1", "1e308", "-0.0", "nan", "inf", "\"text\"", "[]", "1e-320", "true",
];

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), 1usize..8).prop_map(|(at, len)| Edit::Delete { at, len }),
        (any::<usize>(), prop::sample::select(&FRAGMENTS[..]))
            .prop_map(|(at, fragment)| Edit::Insert { at, fragment }),
        (any::<usize>(), prop::sample::select(&NUMBERS[..]))
            .prop_map(|(at, value)| Edit::Number { at, value }),
        any::<usize>().prop_map(|line| Edit::DropLine { line }),
        any::<usize>().prop_map(|line| Edit::DuplicateLine { line }),
    ]
}

fn floor_char_boundary(text: &str, at: usize) -> usize {
    (0..=at.min(text.len()))
        .rev()
        .find(|&i| text.is_char_boundary(i))
        .unwrap_or(0)
}

fn apply(text: &str, edit: &Edit) -> String {
    let mut t = text.to_string();
    match *edit {
        Edit::Delete { at, len } => {
            let start = floor_char_boundary(&t, at % (t.len() + 1));
            let end = floor_char_boundary(&t, start + len);
            t.replace_range(start..end, "");
        }
        Edit::Insert { at, fragment } => {
            let at = floor_char_boundary(&t, at % (t.len() + 1));
            t.insert_str(at, fragment);
        }
        Edit::Number { at, value } => {
            let digits: Vec<usize> = t
                .match_indices(|c: char| c.is_ascii_digit())
                .map(|(i, _)| i)
                .collect();
            if let Some(&start) = digits.get(at % digits.len().max(1)) {
                let end = t[start..]
                    .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e' || c == '-'))
                    .map_or(t.len(), |n| start + n);
                t.replace_range(start..end, value);
            }
        }
        Edit::DropLine { line } | Edit::DuplicateLine { line } => {
            let mut lines: Vec<&str> = t.lines().collect();
            let k = line % lines.len().max(1);
            if matches!(edit, Edit::DropLine { .. }) {
                lines.remove(k);
            } else {
                lines.insert(k, lines[k]);
            }
            t = lines.join("\n");
        }
    }
    t
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn mutated_models_never_panic_the_loader(model in 0usize..MODELS.len(), edits in prop::collection::vec(edit(), 1..4)) {
        let mut text = MODELS[model].to_string();
        for e in &edits {
            text = apply(&text, e);
        }
        match codegen::model::parse(&text, "mutated.toml") {
            Ok(m) => prop_assert!(m.dof() > 0),
            Err(codegen::ModelError::Invalid(e)) => {
                let lines = text.lines().count().max(1) + 1;
                prop_assert!(e.line >= 1 && e.line <= lines, "line {} of {}", e.line, lines);
                prop_assert!(!e.message.is_empty());
            }
            Err(other) => prop_assert!(false, "unexpected error {other}"),
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn mutated_models_that_load_also_generate(edits in prop::collection::vec(edit(), 1..3), bake in any::<bool>()) {
        let mut text = MODELS[2].to_string();
        if bake {
            text = text.replacen("gravity =", "bake_parameters = true\ngravity =", 1);
        }
        for e in &edits {
            text = apply(&text, e);
        }
        // Whatever the loader accepts, the generator turns into Rust or an error located in
        // the file (huge values baked in can overflow to infinity; a zeroed inertia can leave
        // a coordinate without any), never a panic.
        if codegen::model::parse(&text, "mutated.toml").is_ok() {
            match codegen::generate(&text, "mutated.toml") {
                Ok(g) => prop_assert!(g.source().starts_with("// @generated")),
                Err(codegen::Error::Model(codegen::ModelError::Invalid(e))) => {
                    prop_assert!(e.path == "mutated.toml" && e.line >= 1, "{e}");
                }
                Err(e) => prop_assert!(false, "an error without a location: {e}"),
            }
        }
    }
}

/// models/urdf/puma_arm.urdf with the `k`-th number of its attributes replaced by `value`.
fn urdf_with(k: usize, value: &str) -> String {
    let text = include_str!("../../models/urdf/puma_arm.urdf");
    let numbers: Vec<(usize, usize)> = text
        .match_indices('"')
        .collect::<Vec<_>>()
        .chunks(2)
        .filter_map(|pair| match pair {
            [(a, _), (b, _)] => Some((a + 1, *b)),
            _ => None,
        })
        .filter(|&(a, b)| {
            text[a..b]
                .split_whitespace()
                .all(|w| w.parse::<f64>().is_ok())
                && a < b
        })
        .collect();
    let (a, b) = numbers[k % numbers.len()];
    let mut words: Vec<String> = text[a..b].split_whitespace().map(String::from).collect();
    let i = k / numbers.len() % words.len();
    words[i] = value.to_string();
    format!("{}{}{}", &text[..a], words.join(" "), &text[b..])
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    /// Any number of the URDF file replaced (NaN, infinities, huge, tiny, negative): the model
    /// generates or fails with an error located in the model file, never a panic.
    #[test]
    fn urdf_values_never_panic_the_generator(k in any::<usize>(), value in prop::sample::select(&["nan", "inf", "-inf", "1e308", "-1e308", "1e-320", "-1", "0", "1e200"][..])) {
        let dir = std::env::temp_dir().join(format!("urdf-values-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("arm.urdf"), urdf_with(k, value)).unwrap();
        let model = "name = \"m\"\ngravity = [0.0, 0.0, -9.81]\n\n[[arm]]\nname = \"arm\"\nmount = [0.0, 0.0, 0.0]\nurdf = { file = \"arm.urdf\", base = \"base_link\", tip = \"flange\" }\n";
        match codegen::generate_in(model, "m.toml", &dir) {
            Ok(g) => prop_assert!(g.source().starts_with("// @generated")),
            Err(codegen::Error::Model(codegen::ModelError::Invalid(e))) => {
                prop_assert!(e.path == "m.toml" && e.line >= 1, "{e}");
            }
            Err(e) => prop_assert!(false, "an error without a location: {e}"),
        }
    }
}
