//! A function's output stores moved up to just after the last value each reads.
//!
//! A schedule computes every temporary before the outputs are written, so a value an output
//! needs stays live from where it is computed to the end of the function. In the fused H + C + G
//! of a 25-coordinate model that kept hundreds of values live at once, and a third of the
//! function's instructions were stack spills and reloads. Placed as early as it can run, a store
//! ends its value's life there. A `let` among the stores (the name of a symmetric entry written
//! to both halves) moves the same way, and the stores that read it follow it.

use rustc_hash::FxHashMap as HashMap;

use super::ir::{Name, Statement};

/// `computed` (bindings and the schedule's `let`s, none of which reads an output) with each
/// statement of `stores` placed right after the last statement it reads from, in their order
/// where several land at one place. Unchanged order when a store changes a local (`x -= ...`)
/// or is a block: then moving it could change what another statement reads.
pub(super) fn early(computed: Vec<Statement>, stores: Vec<Statement>) -> Vec<Statement> {
    let movable = stores.iter().all(|s| {
        matches!(
            s,
            Statement::Let(..) | Statement::Assign(..) | Statement::Return(_)
        ) && s.assigned().is_none()
    });
    if !movable {
        return computed.into_iter().chain(stores).collect();
    }
    // Where each name is defined: the index of the statement after which it can be read.
    let mut ready: HashMap<Name, usize> = HashMap::default();
    for (index, statement) in computed.iter().enumerate() {
        for binding in statement.defined() {
            ready.insert(binding.name.clone(), index + 1);
        }
    }
    let mut placed: Vec<Vec<Statement>> = (0..=computed.len()).map(|_| Vec::new()).collect();
    for store in stores {
        let mut slot = 0;
        store.for_each_local(&mut |name| {
            if let Some(&at) = ready.get(name) {
                slot = slot.max(at);
            }
        });
        for binding in store.defined() {
            ready.insert(binding.name.clone(), slot);
        }
        placed[slot].push(store);
    }
    let mut out = Vec::new();
    let mut placed = placed.into_iter();
    out.extend(placed.next().unwrap_or_default());
    for (statement, after) in computed.into_iter().zip(placed) {
        out.push(statement);
        out.extend(after);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::emit::ir::{Assign, Atom, Binding, Expr, Func, Index, Op, Place};
    use crate::emit::text::render;

    fn v(name: &str) -> Expr {
        Expr::local(&Name::from(name))
    }

    fn bind(name: &str, value: Expr) -> Statement {
        Statement::bind(&Name::from(name), value)
    }

    fn store(array: &'static str, index: &[usize], value: Expr) -> Statement {
        Statement::store(array, index.iter().map(|&i| Index::At(i)).collect(), value)
    }

    fn text(body: &[Statement]) -> String {
        let mut out = String::new();
        render(&mut out, body, 0);
        out
    }

    #[test]
    fn each_store_follows_the_last_value_it_reads() {
        let pair = ["s_a", "c_a"]
            .map(|n| Binding::new(&Name::from(n)))
            .to_vec();
        let mass = Expr::Atom(Atom::Param(Name::from("m")));
        let computed = vec![
            bind("a", Expr::element("q", vec![Index::At(0)])),
            Statement::Let(pair, Expr::call(Func::Sincos, vec![v("a")])),
            bind("b", mass.then(Op::Mul, v("s_a"))),
            bind("d", v("b").then(Op::Mul, v("c_a"))),
        ];
        let stores = vec![
            store("h", &[0, 0], Expr::number(0.0)),
            store("h", &[0, 1], v("s_a")),
            bind("h_0_2", v("b").then(Op::Add, v("b"))),
            store("h", &[0, 2], v("h_0_2")),
            store("h", &[2, 0], v("h_0_2")),
            store("g", &[0], v("d")),
        ];
        let expected = "h[0][0] = 0.0;\nlet a = q[0];\nlet (s_a, c_a) = sincos(a);\nh[0][1] = s_a;\nlet b = p.m * s_a;\nlet h_0_2 = b + b;\nh[0][2] = h_0_2;\nh[2][0] = h_0_2;\nlet d = b * c_a;\ng[0] = d;\n";
        assert_eq!(text(&early(computed, stores)), expected);
    }

    #[test]
    fn a_store_that_changes_a_local_keeps_everything_in_place() {
        let a = Name::from("a");
        let computed = vec![Statement::Let(
            vec![Binding::mutable(&a)],
            Expr::element("q", vec![Index::At(0)]),
        )];
        let stores = vec![
            store("c", &[0], v("a")),
            Statement::Assign(Place::Local(a), Assign::Sub, Expr::number(1.0)),
        ];
        assert_eq!(
            text(&early(computed, stores)),
            "let mut a = q[0];\nc[0] = a;\na -= 1.0;\n"
        );
    }
}
