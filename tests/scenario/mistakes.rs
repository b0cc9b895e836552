//! Mistakes in scenario files, located and explained before a run starts.

use super::*;

#[test]
fn a_run_with_a_zero_interval_is_refused() {
    let mut sim = free_platform(9e3);
    let result = sim.run(
        Integrator::Rk4 { step: 1e-3 },
        0.0,
        lively_start(),
        1.0,
        0.0,
        |_| {},
    );
    assert_eq!(
        result.unwrap_err(),
        generated::runtime::SimError::InvalidRun
    );
}

#[test]
fn scenario_mistakes_are_located_and_hinted() {
    let root = verification::root();
    let text = std::fs::read_to_string(root.join("models/two_puma.paper.toml")).unwrap();
    let cases = [
        (
            text.replace("a2_q3 = {", "a2_q4 = {"),
            "the model has no coordinate `a2_q4`",
            Some("did you mean `a2_q1`?"),
        ),
        (
            text.replace("rear_right = {", "rear_rigth = {"),
            "the model has no corner `rear_rigth`",
            Some("did you mean `rear_right`?"),
        ),
        (
            text.replace("duration = 5.0", "duration = -5.0"),
            "duration must be positive, got -5",
            None,
        ),
        (
            text.replace("kind = \"adaptive\"", "kind = \"euler\""),
            "unknown variant `euler`",
            None,
        ),
        (
            text.replace("tolerance = 1e-10", "tolerance = 1e-300"),
            "the integrator's tolerance 1e-300 is below what f64 arithmetic can deliver",
            None,
        ),
        (
            text.replace("max_step = 0.005", "max_step = 1e-300"),
            "is below the resolution of the time over this run",
            None,
        ),
        (
            text.replace("output_interval = 0.01", "output_interval = 1e-9"),
            "more than a run writes",
            None,
        ),
        (
            text.replace("rates = { x = 2.0 }", "rates = { x = nan }"),
            "`nan` is not a finite number",
            None,
        ),
        (
            text.replace(
                "wavelength = 0.6, speed = 2.0, offset = 1.0 }\nfront_right",
                "wavelength = inf, speed = 2.0, offset = 1.0 }\nfront_right",
            ),
            "`inf` is not a finite number",
            None,
        ),
        (
            format!("{text}\n[parameters]\na1_q1_mass = -80.0\n"),
            "parameter `a1_q1_mass` must be positive, got -80",
            None,
        ),
        (
            format!(
                "{text}\n[[force]]\ncoordinate = \"a1_q1\"\nvalue = 1.0\nstart = 2.0\nend = 1.0\n"
            ),
            "a force's window must end after it starts",
            None,
        ),
        (
            format!("{text}\n[[force]]\nplatform_force = [0.0, 0.0, -500.0, 1.0]\n"),
            "`platform_force` must have 3 components (x, y, z), got 4",
            None,
        ),
        (
            text.replace(
                "model = \"two_puma\"",
                "model = \"two_puma\"\ncontact = \"sticky\"",
            ),
            "unknown contact `sticky`",
            None,
        ),
        (
            format!("{text}\n[stability]\nthreshold = \"low\"\n"),
            "invalid type: string \"low\", expected f64",
            None,
        ),
        (
            format!("{text}\n[stability]\nmeasure = \"tilt\"\nthreshold = 1.0\n"),
            "unknown stability measure `tilt`",
            None,
        ),
        (
            format!("{text}\n[stability]\nthreshold = -100.0\n"),
            "the stability `threshold` must not be negative, got -100",
            None,
        ),
    ];
    for (broken, message, help) in cases {
        let scenario = Scenario::parse(broken, "paper.toml");
        let err = match scenario {
            Err(e) => e,
            Ok(s) => match simulation::run(&s, &root.join("models"), false) {
                Err(e) => e
                    .downcast::<lab::scenario::ScenarioError>()
                    .expect("a scenario error"),
                Ok(_) => panic!("accepted: {message}"),
            },
        };
        let text = err.to_string();
        assert!(
            text.starts_with("paper.toml:") && text.contains(message),
            "{text}"
        );
        let hint = miette::Diagnostic::help(&err).map(|h| h.to_string());
        assert_eq!(hint.as_deref(), help, "{text}");
    }
}

#[test]
fn a_road_table_without_a_header_is_refused() {
    let root = verification::root();
    let dir = root.join("target/scenario-tests");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("no_header.csv"), "0.0,0.0\n1.0,0.05\n").unwrap();
    let text = std::fs::read_to_string(root.join("models/two_puma.paper.toml"))
        .unwrap()
        .replace(
            "rear_right = { kind = \"sinusoid\", amplitude = 0.16, wavelength = 0.6, speed = 2.0, offset = -1.0 }",
            "rear_right = { kind = \"table\", file = \"no_header.csv\" }",
        );
    let scenario = Scenario::parse(text, "paper.toml").unwrap();
    let err = simulation::run(&scenario, &dir, false)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("road table `no_header.csv`: line 1 must be a header such as `t,h`"),
        "{err}"
    );
}

#[test]
fn constraint_mistakes_are_located() {
    let root = verification::root();
    let text = std::fs::read_to_string(root.join("models/two_puma6.carry.toml")).unwrap();
    let cases = [
        (
            text.replace("b = \"a2_tool\"", "b = \"a2_tol\""),
            "the model has no frame `a2_tol`; it has a1_tool, a2_tool, deck",
        ),
        (
            text.replace("kind = \"weld\"", "kind = \"hinge\""),
            "unknown constraint kind `hinge`, expected `weld` or `point`",
        ),
        (
            text.replace("b = \"a2_tool\"", "b = \"a1_tool\""),
            "a constraint joins two different frames",
        ),
        (
            {
                let start = text.find("[[constraint]]").unwrap();
                let end = text.find("[controller]").unwrap();
                format!("{}{}", &text[..start], &text[end..])
            },
            "the `carry` controller drives a closed chain: it needs the [[constraint]] tables that close its loops (the controllers that drive a tree: `turn`)",
        ),
        (
            {
                let turn = std::fs::read_to_string(root.join("models/two_puma.tip.toml")).unwrap();
                let table = &turn[turn.find("[controller]").unwrap()..];
                format!("{}{table}", &text[..text.find("[controller]").unwrap()])
            },
            "the `turn` controller drives a tree: a scenario with [[constraint]] tables takes a controller that drives a closed chain: `carry`",
        ),
    ];
    for (broken, message) in cases {
        let scenario = Scenario::parse(broken, "carry.toml").unwrap();
        let err = simulation::run(&scenario, &root.join("models"), false)
            .expect_err(message)
            .downcast::<lab::scenario::ScenarioError>()
            .expect("a scenario error");
        let text = err.to_string();
        assert!(
            text.starts_with("carry.toml:") && text.contains(message),
            "{text}"
        );
    }
}

#[test]
fn overrides_obey_the_rules_of_the_model_file() {
    let rk4 = "kind = \"rk4\"\nstep = 0.001";
    for (parameters, message) in [
        (
            "arm_q_friction = -1.0",
            "parameter `arm_q_friction` must not be negative, got -1",
        ),
        (
            "arm_q_armature = -0.5",
            "parameter `arm_q_armature` must not be negative, got -0.5",
        ),
        ("arm_q_mass = 1e300", "`1e300` is out of range"),
    ] {
        let text = short_scenario(
            "geared_pendulum",
            rk4,
            &format!("\n[parameters]\n{parameters}\n"),
        );
        let e = scenario_error(text, "pendulum.toml");
        assert!(
            e.starts_with("pendulum.toml:13:") && e.contains(message),
            "{e}"
        );
    }
    // An off-diagonal entry is any number alone, but with the diagonal it keeps it must leave
    // the inertia positive semi-definite.
    let text = short_scenario(
        "plain_names",
        rk4,
        "\n[parameters]\nplatform_inertia_xy = 5000.0\n",
    );
    let e = scenario_error(text, "plain.toml");
    assert!(
        e.starts_with("plain.toml:13:")
            && e.contains("with `platform_inertia_xy` = 5000, `platform_inertia`: the inertia matrix is not positive semi-definite"),
        "{e}"
    );
}

#[test]
fn constraints_that_hold_nothing_new_are_refused_with_their_place() {
    let root = verification::root();
    let text = std::fs::read_to_string(root.join("models/two_puma6.carry.toml"))
        .unwrap()
        .replace("duration = 12.5", "duration = 0.05");
    let second = |kind: &str, a: &str, b: &str, extra: &str| {
        let at = text.find("[controller]").unwrap();
        format!(
            "{}[[constraint]]\nname = \"second\"\nkind = \"{kind}\"\na = \"{a}\"\nb = \"{b}\"\n{extra}\n{}",
            &text[..at],
            &text[at..]
        )
    };
    let cases = [
        (
            second("point", "a2_tool", "a1_tool", ""),
            "carry.toml:40:8: constraint `second` joins the frames that constraint `grip` (carry.toml:33:8) joins already",
        ),
        (
            second(
                "point",
                "deck",
                "a1_tool",
                "stabilization = { frequency = 5.0, damping_ratio = 1.0 }",
            ),
            "constraint `second` asks for another stabilization than constraint `grip` (carry.toml:33:8)",
        ),
        (
            text.replace(
                "stabilization = { frequency = 20.0,",
                "stabilization = { frequency = 1e200,",
            ),
            "`1e200` is out of range",
        ),
        (
            text.replace(
                "stabilization = { frequency = 20.0,",
                "stabilization = { frequency = 1e6,",
            ),
            "must be at most 1e4 rad/s",
        ),
    ];
    for (broken, message) in cases {
        let e = scenario_error(broken, "carry.toml");
        assert!(e.contains(message), "{e}");
    }
    // Three constraints each of which holds, but whose rows together hold one thing twice:
    // a1's hand welded to the platform and a2's hand pinned to it make a2's hand pinned to a1's.
    let mut redundant = text.clone();
    let at = redundant.find("[controller]").unwrap();
    redundant.truncate(at);
    let start = redundant.find("[[constraint]]").unwrap();
    redundant.truncate(start);
    redundant.push_str(
        "[[constraint]]\nname = \"weld_1\"\nkind = \"weld\"\na = \"deck\"\nb = \"a1_tool\"\n\n[[constraint]]\nname = \"pin_2\"\nkind = \"point\"\na = \"deck\"\nb = \"a2_tool\"\n\n[[constraint]]\nname = \"pin_12\"\nkind = \"point\"\na = \"a1_tool\"\nb = \"a2_tool\"\n",
    );
    let e = scenario_error(redundant, "carry.toml");
    assert!(
        e.contains("constraints `weld_1` (carry.toml:") && e.contains("hold the same motion twice"),
        "{e}"
    );
}

#[test]
fn two_frames_of_one_body_make_no_constraint() {
    let root = verification::root();
    let model_text = std::fs::read_to_string(root.join("models/two_puma6.toml")).unwrap()
        + "\n[[frame]]\nname = \"bumper\"\nbody = \"platform\"\nposition = [1.0, 0.0, 0.0]\n";
    let model =
        codegen::model::parse_in(&model_text, "two_puma6.toml", &root.join("models")).unwrap();
    let text = std::fs::read_to_string(root.join("models/two_puma6.carry.toml"))
        .unwrap()
        .replace(
            "a = \"a1_tool\"\nb = \"a2_tool\"",
            "a = \"deck\"\nb = \"bumper\"",
        );
    let scenario = Scenario::parse(text, "carry.toml").unwrap();
    let e = scenario.check_against(&model).unwrap_err().to_string();
    assert!(
        e.starts_with("carry.toml:33:8: constraint `grip` joins frames `deck` and `bumper`, which are both fixed to the platform"),
        "{e}"
    );
}

/// A measure asked of a model without a support polygon, and unilateral wheels in a run with
/// constraints (which has no event location yet), are refused at their line.
#[test]
fn stability_and_contact_mistakes_are_located() {
    let root = verification::root();
    let pendulum = "model = \"pendulum\"\nduration = 1.0\noutput_interval = 0.01\n\n[integrator]\nkind = \"rk4\"\nstep = 0.001\n\n[initial]\nkind = \"explicit\"\n\n[stability]\nthreshold = 1.0\n";
    let carry = std::fs::read_to_string(root.join("models/two_puma6.carry.toml"))
        .unwrap()
        .replace(
            "model = \"two_puma6\"",
            "model = \"two_puma6\"\ncontact = \"unilateral\"",
        );
    for (text, message, line) in [
        (
            pendulum.to_string(),
            "the model has 0 suspension corners: with fewer than three there is no support polygon",
            12,
        ),
        (
            carry,
            "unilateral corners in a run with constraints (`grip`",
            11,
        ),
    ] {
        let scenario = Scenario::parse(text, "case.toml").unwrap();
        let err = simulation::run(&scenario, &root.join("models"), false)
            .unwrap_err()
            .downcast::<lab::scenario::ScenarioError>()
            .expect("a scenario error");
        let shown = err.to_string();
        assert!(shown.contains(message), "{shown}");
        assert!(shown.starts_with(&format!("case.toml:{line}:")), "{shown}");
    }
}

/// The `turn` and `carry` controllers' settings that the run cannot take, found before it:
/// a heading that is not the platform's angle about the vertical, a swing of a platform
/// coordinate or of one coordinate twice, a turn on a model without a platform, a path too long
/// to tabulate, a controller rate whose ticks would outnumber what a run takes.
#[test]
fn controller_mistakes_are_located_before_the_run() {
    let root = verification::root();
    let tip = std::fs::read_to_string(root.join("models/two_puma.tip.toml")).unwrap();
    let two_puma = codegen::model::load(&root.join("models/two_puma.toml")).unwrap();
    let checked = |text: String, model: &codegen::Model| -> String {
        let scenario = match Scenario::parse(text, "case.toml") {
            Ok(s) => s,
            Err(e) => return e.to_string(),
        };
        if let Err(e) = scenario.check_against(model) {
            return e.to_string();
        }
        match simulation::run(&scenario, &root.join("models"), false) {
            Ok(_) => "accepted".to_string(),
            Err(e) => format!("{e:#}"),
        }
    };
    for (from, to, message) in [
        (
            "heading = \"yaw\"",
            "heading = \"a1_q1\"",
            "the turn's `heading = \"a1_q1\"` is not one of the platform's angles: the heading is the platform's angle about the vertical, `yaw`",
        ),
        (
            "heading = \"yaw\"",
            "heading = \"roll\"",
            "the turn's `heading = \"roll\"` is the platform's angle about x",
        ),
        (
            "coordinates = [\"a1_q1\"], to = [-1.3089969389957472]",
            "coordinates = [\"a1_q1\", \"a1_q1\"], to = [-1.3, 0.2]",
            "the swing's `coordinates` name `a1_q1` twice",
        ),
        (
            "coordinates = [\"a1_q1\"]",
            "coordinates = [\"yaw\"]",
            "the swing's `coordinates` name `yaw`, a platform coordinate",
        ),
        (
            "straight = 2.0 ",
            "straight = 1e7 ",
            "is 1.000e7 m to the end of the arc, longer than the 1000 m a turn takes",
        ),
    ] {
        assert!(tip.contains(from), "{from}");
        let shown = checked(tip.replace(from, to), &two_puma);
        assert!(shown.contains(message), "{to}: {shown}");
        assert!(shown.starts_with("case.toml:58:1:"), "{to}: {shown}");
    }
    // A turn on arms that stand on the ground.
    let pendulum = codegen::model::load(&root.join("models/double_pendulum.toml")).unwrap();
    let fixed = tip.replace("model = \"two_puma\"", "model = \"double_pendulum\"");
    let shown = checked(fixed, &pendulum);
    assert!(
        shown.contains("the `turn` controller drives a platform along a path, and model `double_pendulum` has none"),
        "{shown}"
    );
    // The carrying controller at a billion ticks a second.
    let carry = std::fs::read_to_string(root.join("models/two_puma6.carry.toml")).unwrap();
    let model = codegen::model::load(&root.join("models/two_puma6.toml")).unwrap();
    let fast = carry.replace("rate = 1000.0 ", "rate = 1e9 ");
    assert_ne!(fast, carry);
    let shown = checked(fast, &model);
    assert!(
        shown.contains("the controller's `rate` of 1000000000 Hz over")
            && shown.contains("ticks, more than a run takes (1e7)"),
        "{shown}"
    );
}

/// Corners the model file makes unilateral cannot run in a constrained run (no event location
/// there yet): refused as the scenario's own `contact = "unilateral"` is, at the first
/// constraint, and `contact = "linear"` in the scenario runs them as the paper's.
#[test]
fn unilateral_corners_of_the_model_file_are_refused_in_a_constrained_run() {
    use generated::models::two_puma6::{self, TwoPuma6};
    use generated::{Contact, Dynamics, Kinematics, Parameters};
    let root = verification::root();
    let carry = std::fs::read_to_string(root.join("models/two_puma6.carry.toml")).unwrap();
    let resolve = |text: String, contact: [Contact; 4]| {
        let scenario = Scenario::parse(text, "case.toml").unwrap();
        scenario
            .resolve(
                &TwoPuma6::COORDINATES,
                &TwoPuma6::CORNER_NAMES,
                &contact,
                two_puma6::Params::NAMES,
                &|name| two_puma6::Params::default().get(name),
                &TwoPuma6::FRAME_NAMES,
                &root.join("models"),
            )
            .map(|_| ())
    };
    let linear = [Contact::Linear; 4];
    let mut two_unilateral = linear;
    two_unilateral[1] = Contact::Unilateral;
    two_unilateral[3] = Contact::Unilateral;
    assert!(resolve(carry.clone(), linear).is_ok());
    let shown = resolve(carry.clone(), two_unilateral)
        .unwrap_err()
        .to_string();
    let constraint_line = carry
        .lines()
        .position(|l| l.starts_with("name = \"grip\""))
        .unwrap()
        + 1;
    assert!(
        shown.starts_with(&format!("case.toml:{constraint_line}:")),
        "{shown}"
    );
    assert!(
        shown.contains("the model file makes corners `front_right`, `rear_right` unilateral"),
        "{shown}"
    );
    let overridden = carry.replace(
        "model = \"two_puma6\"",
        "model = \"two_puma6\"\ncontact = \"linear\"",
    );
    assert!(resolve(overridden, two_unilateral).is_ok());
}

/// `cargo xtask sim SCENARIO`: the scenario names its model, read from beside it; a model file
/// alone is named as such, with the scenarios there are.
#[test]
fn a_scenario_alone_finds_its_model_and_a_model_alone_is_named() {
    let root = verification::root();
    let scenario = root.join("models/two_puma.unilateral.toml");
    assert_eq!(
        lab::scenario::files::model_beside(&scenario, "two_puma").unwrap(),
        root.join("models/two_puma.toml")
    );
    let elsewhere = scratch("scenario-alone").join("two_puma.unilateral.toml");
    let e = lab::scenario::files::model_beside(&elsewhere, "two_puma").unwrap_err();
    assert!(
        e.contains("its folder has no two_puma.toml: give the model file first"),
        "{e}"
    );
    let model = root.join("models/two_puma.toml");
    let text = std::fs::read_to_string(&model).unwrap();
    let e = lab::scenario::files::model_file_given_alone(&model, &text).unwrap();
    assert!(
        e.contains("is the model file of `two_puma`, not a scenario"),
        "{e}"
    );
    assert!(e.contains("models/two_puma.unilateral.toml"), "{e}");
    assert!(!e.contains("models/two_puma.toml,"), "{e}");
    let scenario_text = std::fs::read_to_string(&scenario).unwrap();
    assert_eq!(
        lab::scenario::files::model_file_given_alone(&scenario, &scenario_text),
        None
    );
}
