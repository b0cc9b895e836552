//! The figures, the animation and the picture of a run, and a reference table that is not one.

use super::*;

#[test]
fn the_figures_compare_every_plotted_column_with_the_reference() {
    let ours = run_file("models/two_puma.paper.toml");
    let table = reference_table();
    let model = codegen::model::load(&verification::root().join("models/two_puma.toml")).unwrap();
    let out = scratch("figures");
    let runs = lab::pictures::plot::Runs::DEFAULT;
    let figures =
        lab::pictures::figures::plot_report(&ours, &model, &out, Some(&table), runs).unwrap();
    // The reference has t, x, y (not plotted), then z, the angles and the torques.
    let expected: Vec<&str> = table.columns[3..].iter().map(String::as_str).collect();
    assert_eq!(figures.compared, expected);
    // A compared figure has the difference axis under the plot: it is taller than a plain one.
    let (_, compared) = png_size(&out.join("pitch.png"));
    let (_, plain) = png_size(&out.join("wheel_loads.png"));
    assert!(compared > plain + 150, "{compared} px against {plain} px");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn the_animation_has_a_frame_every_forty_milliseconds() {
    let root = verification::root();
    let ours = run_file("models/two_puma.paper.toml");
    let model = codegen::model::load(&root.join("models/two_puma.toml")).unwrap();
    let path = "models/two_puma.paper.toml";
    let scenario = Scenario::load(&root.join(path), path).unwrap();
    let corners: Vec<&str> = model.corners.iter().map(|c| c.name.as_str()).collect();
    let roads = scenario.road_under(&corners, &root.join("models")).unwrap();
    let out = scratch("animation");
    let file = out.join("animation.gif");
    let animation = lab::pictures::animate::animation(&file, &model, &ours, &roads, false).unwrap();
    // 5 s from t = 0, both ends included.
    assert_eq!(animation.frames, 126);
    assert_eq!(animation.interval, lab::pictures::animate::FRAME_INTERVAL);
    assert_eq!(&std::fs::read(&file).unwrap()[..6], b"GIF89a");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn the_picture_of_a_model_has_its_four_views() {
    let root = verification::root();
    let model = codegen::model::load(&root.join("models/two_puma6.toml")).unwrap();
    let skeleton = codegen::skeleton::at(&model, &vec![0.0; model.dof()], &[]);
    let out = scratch("picture");
    let file = out.join("two_puma6.png");
    lab::pictures::view::picture(&file, &skeleton, "two_puma6").unwrap();
    assert_eq!(png_size(&file), (1600, 1270));
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_reference_that_is_not_a_table_of_numbers_is_refused_with_the_place() {
    let e = simulation::Table::parse("t,z\n0,1\n0.01,abc\n").unwrap_err();
    assert_eq!(e.to_string(), "line 3, field 2: `abc` is not a number");
    let e = simulation::Table::parse("t,z\n0,1,2\n").unwrap_err();
    assert_eq!(e.to_string(), "line 2 has 3 fields, the header 2");
    assert!(simulation::Table::parse("").is_err());
    for (text, message) in [
        (
            "t,z\n0,1\n0.01,nan\n",
            "line 3, field 2: `nan` is not a finite number",
        ),
        (
            "t,z\n0,inf\n0.01,1\n",
            "line 2, field 2: `inf` is not a finite number",
        ),
        (
            "time,z\n0,1\n0.01,1\n",
            "line 1: the header has no column `t` (time)",
        ),
        (
            "t,z,z\n0,1,1\n0.01,1,1\n",
            "line 1: the CSV would have two columns `z`",
        ),
        ("t,z\n", "the reference has 0 rows of numbers"),
        ("t,z\n0,1\n", "the reference has 1 rows of numbers"),
        (
            "t,z\n0,1\n0.02,1\n0.01,1\n",
            "line 4: the time 0.01 does not come after the time before it, 0.02",
        ),
        (
            "t,z\n0,1\n0,1\n",
            "line 3: the time 0 does not come after the time before it, 0",
        ),
    ] {
        let e = simulation::Table::parse(text).unwrap_err().to_string();
        assert!(e.starts_with(message), "{text:?}: {e}");
    }
}

#[test]
fn two_laws_errors_are_drawn_by_size_on_a_log_scale_and_named() {
    let computed = shortened_carry("two_puma6.carry.toml", 0.3, &[]);
    let impedance = shortened_carry("two_puma6.carry_impedance.toml", 0.3, &[]);
    let table = lab::run::Table::parse(&impedance.csv()).unwrap();
    let model = codegen::model::load(&verification::root().join("models/two_puma6.toml")).unwrap();
    let out = scratch("two_laws");
    let runs = lab::pictures::plot::Runs {
        ours: "computed law",
        reference: "impedance law",
    };
    let figures =
        lab::pictures::figures::plot_report(&computed, &model, &out, Some(&table), runs).unwrap();
    for column in ["object_error_x", "object_error_angle", "grip_squeeze"] {
        assert!(figures.compared.iter().any(|c| c == column), "{column}");
    }
    // The errors' figure is two log panels (position, orientation) with no difference axis;
    // the squeeze's a compared figure with one.
    let (_, errors) = png_size(&out.join("object_error.png"));
    let (_, squeeze) = png_size(&out.join("grip_squeeze.png"));
    assert_eq!(
        errors,
        64 + 2 * 300 + 20,
        "two panels under a one-row legend"
    );
    assert!(squeeze > errors, "{squeeze} px against {errors} px");
    let _ = std::fs::remove_dir_all(&out);
}
