//! The C interface's own checks (generated `c_abi.rs` over `generated::ffi`), called as a C
//! caller calls it: an output that shares memory with an input or another output, and an input
//! that is not finite, are refused with their own codes before anything is written; outputs side
//! by side in one buffer are not an overlap; the forward dynamics refuse the platform's Euler
//! singularity, where H loses rank, rather than return finite garbage.

use generated::ffi::{NOT_FINITE, OK, OVERLAPPING, SINGULAR};
use generated::models::two_puma::c_abi::{
    two_puma_dynamics_terms, two_puma_euler_singularity_margin, two_puma_forward_dynamics,
};
use generated::models::two_puma::{CORNERS, DOF, Params};

/// What an untouched output holds.
const UNWRITTEN: f64 = 7.25;

/// A state away from every symmetry (each coordinate its own value).
fn state() -> ([f64; DOF], [f64; DOF], [f64; CORNERS], [f64; CORNERS]) {
    let q = core::array::from_fn(|i| 0.1 + 0.07 * i as f64);
    let qd = core::array::from_fn(|i| -0.3 + 0.05 * i as f64);
    (q, qd, [0.01, -0.02, 0.0, 0.03], [0.1, 0.0, -0.1, 0.2])
}

/// `dynamics_terms` through the C interface into `h`, `c`, `g`, returning its code.
fn call(
    q: *const f64,
    qd: *const f64,
    road: &[f64; CORNERS],
    road_rate: &[f64; CORNERS],
    h: *mut f64,
    c: *mut f64,
    g: *mut f64,
) -> i32 {
    let p = Params::default();
    // SAFETY: every pointer points to as many doubles as the header asks for.
    unsafe { two_puma_dynamics_terms(&p, q, qd, road.as_ptr(), road_rate.as_ptr(), h, c, g) }
}

#[test]
fn an_output_on_an_input_is_refused_and_nothing_is_written() {
    let (mut q, mut qd, road, road_rate) = state();
    let (q0, qd0) = (q, qd);
    let mut h = [UNWRITTEN; DOF * DOF];
    let mut c = [UNWRITTEN; DOF];
    let mut g = [UNWRITTEN; DOF];
    // `c = qd`, the mistake the issue found returning 0 with H wrong.
    let code = call(
        q.as_ptr(),
        qd.as_ptr(),
        &road,
        &road_rate,
        h.as_mut_ptr(),
        qd.as_mut_ptr(),
        g.as_mut_ptr(),
    );
    assert_eq!(code, OVERLAPPING);
    // `g = q`.
    let code = call(
        q.as_ptr(),
        qd.as_ptr(),
        &road,
        &road_rate,
        h.as_mut_ptr(),
        c.as_mut_ptr(),
        q.as_mut_ptr(),
    );
    assert_eq!(code, OVERLAPPING);
    // An output whose last doubles are an input's first: one shared double is an overlap.
    let mut buffer = [0.0; DOF * DOF + DOF];
    buffer[DOF * DOF - 1..][..DOF].copy_from_slice(&q);
    let code = call(
        buffer[DOF * DOF - 1..].as_ptr(),
        qd.as_ptr(),
        &road,
        &road_rate,
        buffer.as_mut_ptr(),
        c.as_mut_ptr(),
        g.as_mut_ptr(),
    );
    assert_eq!(code, OVERLAPPING);
    assert_eq!((q, qd), (q0, qd0), "inputs untouched");
    assert!(h.iter().chain(&c).chain(&g).all(|&x| x == UNWRITTEN));
}

#[test]
fn two_outputs_sharing_memory_are_refused_and_outputs_side_by_side_are_not() {
    let (q, qd, road, road_rate) = state();
    // C starting inside H.
    let mut buffer = [UNWRITTEN; DOF * DOF + 2 * DOF];
    let mut g = [UNWRITTEN; DOF];
    let start = buffer.as_mut_ptr();
    // SAFETY: `start + 5` and its 12 doubles lie within `buffer`.
    let inside_h = unsafe { start.add(5) };
    let code = call(
        q.as_ptr(),
        qd.as_ptr(),
        &road,
        &road_rate,
        start,
        inside_h,
        g.as_mut_ptr(),
    );
    assert_eq!(code, OVERLAPPING);
    assert!(buffer.iter().chain(&g).all(|&x| x == UNWRITTEN));

    // H, C and G one after another in one buffer: no byte shared, and the same numbers as
    // three separate arrays.
    // SAFETY: both offsets and their 12 doubles lie within `buffer`.
    let (after_h, after_c) = unsafe { (start.add(DOF * DOF), start.add(DOF * DOF + DOF)) };
    let code = call(
        q.as_ptr(),
        qd.as_ptr(),
        &road,
        &road_rate,
        start,
        after_h,
        after_c,
    );
    assert_eq!(code, OK);
    let mut h = [0.0; DOF * DOF];
    let mut c = [0.0; DOF];
    let code = call(
        q.as_ptr(),
        qd.as_ptr(),
        &road,
        &road_rate,
        h.as_mut_ptr(),
        c.as_mut_ptr(),
        g.as_mut_ptr(),
    );
    assert_eq!(code, OK);
    let separate: Vec<f64> = h.iter().chain(&c).chain(&g).copied().collect();
    assert_eq!(buffer.as_slice(), separate.as_slice());
    // Two inputs may share memory: q and qd both read from one array.
    let code = call(
        q.as_ptr(),
        q.as_ptr(),
        &road,
        &road_rate,
        start,
        after_h,
        after_c,
    );
    assert_eq!(code, OK);
}

#[test]
fn an_input_that_is_not_finite_is_refused_and_nothing_is_written() {
    let (q, qd, road, road_rate) = state();
    let cases: [(&str, usize, f64); 4] = [
        ("q", 4, f64::NAN),
        ("qd", 11, f64::INFINITY),
        ("road", 2, f64::NEG_INFINITY),
        ("road_rate", 0, f64::NAN),
    ];
    for (array, index, bad) in cases {
        let (mut q, mut qd, mut road, mut road_rate) = (q, qd, road, road_rate);
        match array {
            "q" => q[index] = bad,
            "qd" => qd[index] = bad,
            "road" => road[index] = bad,
            _ => road_rate[index] = bad,
        }
        let mut h = [UNWRITTEN; DOF * DOF];
        let mut c = [UNWRITTEN; DOF];
        let mut g = [UNWRITTEN; DOF];
        let code = call(
            q.as_ptr(),
            qd.as_ptr(),
            &road,
            &road_rate,
            h.as_mut_ptr(),
            c.as_mut_ptr(),
            g.as_mut_ptr(),
        );
        assert_eq!(code, NOT_FINITE, "{bad} in {array}[{index}]");
        assert!(
            h.iter().chain(&c).chain(&g).all(|&x| x == UNWRITTEN),
            "{bad} in {array}[{index}]: outputs written"
        );
    }
}

/// The margin through the C interface.
fn margin(q: &[f64; DOF]) -> f64 {
    let mut out = UNWRITTEN;
    // SAFETY: `q` has DOF doubles, `out` one.
    assert_eq!(
        unsafe { two_puma_euler_singularity_margin(q.as_ptr(), &mut out) },
        OK
    );
    out
}

/// The forward dynamics through the C interface: the code and the accelerations.
fn forward_dynamics(q: &[f64; DOF]) -> (i32, [f64; DOF]) {
    let (_, qd, road, road_rate) = state();
    let tau = [0.0; DOF];
    let mut qdd = [UNWRITTEN; DOF];
    let p = Params::default();
    // SAFETY: every pointer points to as many doubles as the header asks for.
    let code = unsafe {
        two_puma_forward_dynamics(
            &p,
            q.as_ptr(),
            qd.as_ptr(),
            tau.as_ptr(),
            road.as_ptr(),
            road_rate.as_ptr(),
            qdd.as_mut_ptr(),
        )
    };
    (code, qdd)
}

#[test]
fn the_forward_dynamics_refuse_the_euler_singularity_and_the_margin_says_how_far_it_is() {
    // two_puma's angles are a Tait-Bryan sequence with roll (q[4]) in the middle: singular at
    // roll = ±π/2, where the margin |cos(roll)| vanishes.
    let (mut q, ..) = state();
    assert_eq!(margin(&q), q[4].cos().abs());
    let (code, qdd) = forward_dynamics(&q);
    assert_eq!(code, OK);
    assert!(qdd.iter().all(|x| x.is_finite() && *x != UNWRITTEN));
    for roll in [
        std::f64::consts::FRAC_PI_2,
        -std::f64::consts::FRAC_PI_2,
        std::f64::consts::FRAC_PI_2 + 5e-4,
    ] {
        q[4] = roll;
        assert!(margin(&q) < generated::SINGULARITY_MARGIN, "{roll}");
        let (code, qdd) = forward_dynamics(&q);
        assert_eq!(code, SINGULAR, "roll {roll}");
        assert!(qdd.iter().all(|&x| x == UNWRITTEN), "roll {roll}: written");
    }
    // Just outside the margin the solve is still made.
    q[4] = std::f64::consts::FRAC_PI_2 - 2e-3;
    assert_eq!(forward_dynamics(&q).0, OK);
}
