//! The local names of one generated function, all given out by one allocator.
//!
//! User names (coordinates, corners, arms) reach the generated code as locals (`a1_q2`,
//! `a1_q2_dot`, `h_front_left`) and inside the generator's own temporaries (`s_yaw`,
//! `w_a1_q1_x`, `t12`, `l_7_6`). Any of them could spell another: a coordinate `c_yaw` is the
//! cosine of a platform angle `yaw`, a platform coordinate `t0` is a temporary, a coordinate
//! `p` is the parameters. So no name is written by formula: every local of a function is asked
//! of one [`Names`], which never gives out a name twice nor one of [`RESERVED`] (the function's
//! arguments and the functions its body calls), adding `_2`, `_3`, ... to a wanted name that is
//! taken. The generated code is therefore correct for every name the validator accepts.

use rustc_hash::FxHashSet as HashSet;

/// Names every function body may refer to other than its locals: the arguments of every
/// generated function and the `crate::math` functions the bodies call.
pub(super) const RESERVED: &[&str] = &[
    "p",
    "q",
    "qd",
    "qdd",
    "tau",
    "road",
    "road_rate",
    "h",
    "c",
    "g",
    "jb",
    "dtau_dq",
    "dtau_dqd",
    "dtau_dqdd",
    "dqdd_dq",
    "dqdd_dqd",
    "dqdd_dtau",
    "position",
    "rotation",
    "jacobian",
    "velocity",
    "bias",
    "com",
    "com_jacobian",
    "com_bias",
    "loads",
    "sin",
    "cos",
    "sincos",
    "tanh",
    "mul_add",
    "f64",
    // The index of a solve's loop over the columns.
    "j",
    "DOF",
];

/// The names given out in one function.
#[derive(Debug)]
pub(super) struct Names {
    taken: HashSet<String>,
    counter: usize,
}

impl Names {
    /// An allocator that gives out none of [`RESERVED`].
    pub(super) fn new() -> Names {
        Names {
            taken: RESERVED.iter().map(|s| s.to_string()).collect(),
            counter: 0,
        }
    }

    /// `wanted` if it is free, else `wanted_2`, `wanted_3`, ...; taken from now on.
    pub(super) fn fresh(&mut self, wanted: &str) -> String {
        let name = if self.taken.contains(wanted) {
            (2..)
                .map(|k| format!("{wanted}_{k}"))
                .find(|n| !self.taken.contains(n))
                .unwrap_or_default()
        } else {
            wanted.to_string()
        };
        self.taken.insert(name.clone());
        name
    }

    /// The next free temporary `t<k>`.
    pub(super) fn temporary(&mut self) -> String {
        loop {
            let name = format!("t{}", self.counter);
            self.counter += 1;
            if self.taken.insert(name.clone()) {
                return name;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_taken_name_gets_a_suffix_and_reserved_names_are_never_given() {
        let mut names = Names::new();
        assert_eq!(names.fresh("p"), "p_2");
        assert_eq!(names.fresh("t0"), "t0");
        assert_eq!(names.temporary(), "t1");
        assert_eq!(names.fresh("x"), "x");
        assert_eq!(names.fresh("x"), "x_2");
        assert_eq!(names.fresh("x_2"), "x_2_2");
        assert_eq!(names.fresh("sincos"), "sincos_2");
    }
}
