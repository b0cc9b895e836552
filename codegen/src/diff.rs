//! Symbolic differentiation over the expression graph.
//!
//! Two modes, both memoized per node so shared subexpressions are differentiated once:
//! - [`Tangent`], forward mode along a direction given per symbol: a partial derivative
//!   (seed one symbol with 1) or a time derivative along the motion (seed `q_i` with `qd_i`);
//! - [`gradient`], reverse mode: one sweep from a scalar root gives its derivative with respect
//!   to every requested symbol, sharing the adjoints of common subexpressions.
//!
//! Neither mode distributes products over sums, which is what keeps the result compact.

// FxHash: the keys are small integers and nodes, hashed millions of times per model.
use rustc_hash::FxHashMap as HashMap;

use crate::expr::{Arena, Id, Node, Symbol};

/// Forward-mode differentiation along a fixed direction, memoized across calls.
pub struct Tangent {
    seeds: HashMap<Symbol, Id>,
    memo: HashMap<Id, Id>,
}

impl Tangent {
    /// Direction with `d(symbol)/dt = seed` for every listed symbol and zero for all others.
    pub fn new(seeds: impl IntoIterator<Item = (Symbol, Id)>) -> Self {
        Self {
            seeds: seeds.into_iter().collect(),
            memo: HashMap::default(),
        }
    }

    /// The partial derivative with respect to one symbol.
    pub fn partial(arena: &mut Arena, symbol: Symbol) -> Self {
        let one = arena.one();
        Self::new([(symbol, one)])
    }

    /// The derivative of `id` along this direction.
    pub fn apply(&mut self, arena: &mut Arena, id: Id) -> Id {
        if let Some(&d) = self.memo.get(&id) {
            return d;
        }
        let d = match arena.node(id).clone() {
            Node::Const(_) => arena.zero(),
            Node::Symbol(s) => match self.seeds.get(&s) {
                Some(&seed) => seed,
                None => arena.zero(),
            },
            Node::Sum { terms, .. } => {
                let mut parts = Vec::with_capacity(terms.len());
                for (t, c) in terms {
                    parts.push((self.apply(arena, t), Arena::number(c)));
                }
                arena.linear_combination(&parts)
            }
            Node::Product {
                coefficient,
                factors,
            } => {
                let mut parts = Vec::with_capacity(factors.len());
                for k in 0..factors.len() {
                    let dk = self.apply(arena, factors[k].0);
                    if arena.is_zero(dk) {
                        continue;
                    }
                    let partial = product_partial(arena, Arena::number(coefficient), &factors, k);
                    parts.push(arena.mul(partial, dk));
                }
                arena.sum(&parts)
            }
            Node::Sin(a) => {
                let da = self.apply(arena, a);
                let c = arena.cos(a);
                arena.mul(c, da)
            }
            Node::Cos(a) => {
                let da = self.apply(arena, a);
                let s = arena.sin(a);
                let minus_s = arena.neg(s);
                arena.mul(minus_s, da)
            }
            Node::Tanh(a) => {
                let da = self.apply(arena, a);
                let slope = tanh_slope(arena, id);
                arena.mul(slope, da)
            }
        };
        self.memo.insert(id, d);
        d
    }
}

/// `∂(coefficient · Π b_j^e_j) / ∂b_k`, kept as one product (never distributed).
fn product_partial(arena: &mut Arena, coefficient: f64, factors: &[(Id, i32)], k: usize) -> Id {
    let mut reduced = factors.to_vec();
    let exponent = reduced[k].1;
    reduced[k].1 -= 1;
    arena.power_product(coefficient * f64::from(exponent), &reduced)
}

/// Reverse-mode gradient of the scalar `root` with respect to each of `wrt`, in that order.
///
/// One sweep over the nodes `root` depends on, from the root down, accumulating each node's
/// adjoint (the derivative of `root` with respect to that node) as an expression.
pub fn gradient(arena: &mut Arena, root: Id, wrt: &[Symbol]) -> Vec<Id> {
    let reachable = reachable_from(arena, &[root]);
    let relevant = depends_on(arena, &reachable, wrt);
    let mut contributions: HashMap<Id, Vec<Id>> = HashMap::default();
    let one = arena.one();
    contributions.insert(root, vec![one]);
    let mut adjoint: HashMap<Id, Id> = HashMap::default();
    for &id in reachable.iter().rev() {
        if !relevant.contains_key(&id) {
            continue;
        }
        let Some(parts) = contributions.remove(&id) else {
            continue;
        };
        let a = arena.sum(&parts);
        if arena.is_zero(a) {
            continue;
        }
        adjoint.insert(id, a);
        for (operand, local) in local_partials(arena, id) {
            if relevant.contains_key(&operand) {
                let part = arena.mul(a, local);
                contributions.entry(operand).or_default().push(part);
            }
        }
    }
    wrt.iter()
        .map(|&s| {
            let leaf = arena.symbol(s);
            adjoint.get(&leaf).copied().unwrap_or_else(|| arena.zero())
        })
        .collect()
}

/// `(operand, ∂node/∂operand)` for every operand of `id`.
fn local_partials(arena: &mut Arena, id: Id) -> Vec<(Id, Id)> {
    match arena.node(id).clone() {
        Node::Const(_) | Node::Symbol(_) => Vec::new(),
        Node::Sum { terms, .. } => terms
            .into_iter()
            .map(|(t, c)| (t, arena.constant(Arena::number(c))))
            .collect(),
        Node::Product {
            coefficient,
            factors,
        } => (0..factors.len())
            .map(|k| {
                (
                    factors[k].0,
                    product_partial(arena, Arena::number(coefficient), &factors, k),
                )
            })
            .collect(),
        Node::Sin(a) => vec![(a, arena.cos(a))],
        Node::Cos(a) => {
            let s = arena.sin(a);
            vec![(a, arena.neg(s))]
        }
        Node::Tanh(a) => vec![(a, tanh_slope(arena, id))],
    }
}

/// `d tanh(a) / da = 1 - tanh(a)²`, from the node `t = tanh(a)` itself.
fn tanh_slope(arena: &mut Arena, t: Id) -> Id {
    let square = arena.pow(t, 2);
    let one = arena.one();
    arena.sub(one, square)
}

/// Every node reachable from `roots` (roots included), in ascending id order.
pub fn reachable_from(arena: &Arena, roots: &[Id]) -> Vec<Id> {
    let mut seen = vec![false; arena.len()];
    let mut stack: Vec<Id> = roots.to_vec();
    while let Some(id) = stack.pop() {
        if std::mem::replace(&mut seen[id.index()], true) {
            continue;
        }
        arena.for_each_operand(id, |op| stack.push(op));
    }
    (0..arena.len())
        .filter(|&i| seen[i])
        .map(Id::from_index)
        .collect()
}

/// The subset of `nodes` (ascending ids) that depend on at least one symbol of `wrt`.
fn depends_on(arena: &mut Arena, nodes: &[Id], wrt: &[Symbol]) -> HashMap<Id, ()> {
    let leaves: Vec<Id> = wrt.iter().map(|&s| arena.symbol(s)).collect();
    let mut relevant: HashMap<Id, ()> = HashMap::default();
    for &id in nodes {
        let hit =
            leaves.contains(&id) || arena.operands(id).iter().any(|o| relevant.contains_key(o));
        if hit {
            relevant.insert(id, ());
        }
    }
    relevant
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leaf(s: Symbol) -> f64 {
        match s {
            Symbol::Coordinate(i) => 0.4 + 0.3 * i as f64,
            Symbol::Speed(i) => 1.1 - 0.6 * i as f64,
            _ => 0.0,
        }
    }

    /// A small expression with shared subexpressions, powers, sums inside products and trig.
    fn sample(a: &mut Arena) -> Id {
        let x = a.symbol(Symbol::Coordinate(0));
        let y = a.symbol(Symbol::Coordinate(1));
        let v = a.symbol(Symbol::Speed(0));
        let sx = a.sin(x);
        let cy = a.cos(y);
        let inner = a.linear_combination(&[(sx, 2.0), (cy, -1.0), (v, 0.5)]);
        let sq = a.pow(inner, 2);
        let mixed = a.power_product(3.0, &[(sx, 1), (v, 2), (y, -1)]);
        let cos_inner = a.cos(inner);
        a.sum(&[sq, mixed, cos_inner])
    }

    fn finite_difference(a: &Arena, e: Id, s: Symbol) -> f64 {
        let h = 1e-6;
        let shifted = |delta: f64| move |t: Symbol| if t == s { leaf(t) + delta } else { leaf(t) };
        (a.eval(e, &shifted(h)) - a.eval(e, &shifted(-h))) / (2.0 * h)
    }

    #[test]
    fn forward_and_reverse_agree_with_finite_differences() {
        let mut a = Arena::new();
        let e = sample(&mut a);
        let wrt = [
            Symbol::Coordinate(0),
            Symbol::Coordinate(1),
            Symbol::Speed(0),
        ];
        let grad = gradient(&mut a, e, &wrt);
        for (k, &s) in wrt.iter().enumerate() {
            let mut t = Tangent::partial(&mut a, s);
            let forward = t.apply(&mut a, e);
            let fd = finite_difference(&a, e, s);
            let fwd = a.eval(forward, &leaf);
            let rev = a.eval(grad[k], &leaf);
            assert!(
                (fwd - fd).abs() < 1e-7 * (1.0 + fd.abs()),
                "{s:?}: forward {fwd}, fd {fd}"
            );
            assert!(
                (rev - fd).abs() < 1e-7 * (1.0 + fd.abs()),
                "{s:?}: reverse {rev}, fd {fd}"
            );
        }
    }

    #[test]
    fn time_derivative_is_the_chain_rule_along_the_motion() {
        let mut a = Arena::new();
        let e = sample(&mut a);
        // Along q(t) = q + t qd with qd fixed: d/dt e = Σ ∂e/∂q_i qd_i.
        let seeds: Vec<(Symbol, Id)> = (0..2)
            .map(|i| (Symbol::Coordinate(i), a.symbol(Symbol::Speed(i))))
            .collect();
        let mut t = Tangent::new(seeds);
        let de = t.apply(&mut a, e);
        let h = 1e-6;
        let along = |dt: f64| {
            move |s: Symbol| match s {
                Symbol::Coordinate(i) => leaf(s) + dt * leaf(Symbol::Speed(i)),
                _ => leaf(s),
            }
        };
        let fd = (a.eval(e, &along(h)) - a.eval(e, &along(-h))) / (2.0 * h);
        let got = a.eval(de, &leaf);
        assert!(
            (got - fd).abs() < 1e-7 * (1.0 + fd.abs()),
            "got {got}, fd {fd}"
        );
    }

    #[test]
    fn a_symbol_not_present_has_zero_derivative() {
        let mut a = Arena::new();
        let e = sample(&mut a);
        let grad = gradient(&mut a, e, &[Symbol::Speed(5)]);
        assert!(a.is_zero(grad[0]));
    }
}
