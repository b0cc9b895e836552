//! The symbolic engine: a hash-consed arena of expression nodes in canonical form.
//!
//! Not a computer algebra system, only what the Lagrangian derivation needs. Every node lives in
//! one [`Arena`]; building the same node twice returns the same [`Id`], so common subexpressions
//! are shared from birth. Ids are handed out in construction order, so a node's operands always
//! have smaller ids than the node itself: id order is a valid evaluation order, and nothing that
//! reaches the output depends on hash-map iteration order.
//!
//! Canonical forms, applied at construction:
//! - a sum is `constant + Σ ±term`, with like terms merged and terms in id order; a term is never
//!   a constant, and a term scaled by `c` (|c| ≠ 1) is the product node `|c|·term`, so that it is
//!   shared wherever it recurs; a sum used as a term stays one term (it is not flattened), so
//!   the intermediates of the kinematic recursion stay shared;
//! - a product is `coefficient · Π base^exponent`, with equal bases merged and bases in id
//!   order; a base is never a constant, and only small products are flattened into it;
//! - zeros and ones vanish, so structural zeros propagate through every operation.

// FxHash: the keys are small integers and nodes, hashed millions of times per model.
use rustc_hash::FxHashMap as HashMap;

/// Handle of a node in an [`Arena`]. Smaller ids were built earlier.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Id(u32);

impl Id {
    /// Position of the node in the arena, for side tables indexed by node.
    pub fn index(self) -> usize {
        self.0 as usize
    }

    /// The id at a position of the arena; the caller guarantees the position exists.
    pub(crate) fn from_index(index: usize) -> Id {
        Id(index as u32)
    }
}

/// A leaf that stands for a value known only when the generated code runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Symbol {
    /// Generalized coordinate `q[i]`.
    Coordinate(usize),
    /// Generalized speed `qd[i]`, the time derivative of `q[i]`.
    Speed(usize),
    /// Road height under suspension corner `i`.
    Road(usize),
    /// Rate of the road height under suspension corner `i`.
    RoadRate(usize),
    /// Model parameter `i` (a field of the generated `Params`).
    Param(usize),
    /// Generalized acceleration `qdd[i]`, an input of the inverse dynamics.
    Acceleration(usize),
    /// Generalized force `tau[i]`, an input of the forward dynamics.
    Force(usize),
}

/// One node of the expression graph, in canonical form (see the module documentation).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    /// A numeric constant, stored as the bits of an `f64` (never NaN, never `-0.0`).
    Const(u64),
    /// A leaf symbol.
    Symbol(Symbol),
    /// `constant + Σ coefficient·term`, at least one term, terms in id order.
    Sum {
        /// The constant part, as `f64` bits.
        constant: u64,
        /// `(term, coefficient as f64 bits)`, coefficients non-zero.
        terms: Vec<(Id, u64)>,
    },
    /// `coefficient · Π base^exponent`, at least one factor, bases in id order.
    Product {
        /// The numeric coefficient, as `f64` bits, never zero.
        coefficient: u64,
        /// `(base, exponent)`, exponents non-zero.
        factors: Vec<(Id, i32)>,
    },
    /// `sin(argument)`.
    Sin(Id),
    /// `cos(argument)`.
    Cos(Id),
    /// `tanh(argument)`: the smooth sign of Coulomb friction.
    Tanh(Id),
}

/// Products of at most this many factors are flattened into the products that use them, so
/// like factors merge (`x·(x·y) = x²·y`); larger ones are kept whole, and stay shared. Sums of
/// several terms are never flattened into other sums, for the same reason. Measured on
/// two_puma (fused H + C + G): flattening everything gives 4223 operations, this 3682.
const FLATTENED_PRODUCT: usize = 2;

fn bits(x: f64) -> u64 {
    // -0.0 and 0.0 must hash-cons to the same node.
    if x == 0.0 {
        0f64.to_bits()
    } else {
        x.to_bits()
    }
}

fn value(b: u64) -> f64 {
    f64::from_bits(b)
}

/// The arena that owns every node, with the constructors that keep nodes canonical.
#[derive(Default)]
pub struct Arena {
    nodes: Vec<Node>,
    lookup: HashMap<Node, Id>,
    hints: HashMap<Id, String>,
}

impl Arena {
    /// An empty arena.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of nodes built so far.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// True when no node has been built.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The node behind an id.
    pub fn node(&self, id: Id) -> &Node {
        &self.nodes[id.index()]
    }

    fn intern(&mut self, node: Node) -> Id {
        if let Some(&id) = self.lookup.get(&node) {
            return id;
        }
        let id = Id(u32::try_from(self.nodes.len()).expect("more than 2^32 expression nodes"));
        self.nodes.push(node.clone());
        self.lookup.insert(node, id);
        id
    }

    /// Attaches a readable name to a node, used if the emitter gives it a temporary.
    /// The first name given wins, so names follow the order of the derivation.
    pub fn hint(&mut self, id: Id, name: impl Into<String>) {
        if matches!(self.node(id), Node::Const(_) | Node::Symbol(_)) {
            return;
        }
        self.hints.entry(id).or_insert_with(|| name.into());
    }

    /// The readable name attached to a node, if any.
    pub fn hint_of(&self, id: Id) -> Option<&str> {
        self.hints.get(&id).map(String::as_str)
    }

    /// The numeric constant `x`. `x` must be finite: the model is validated before derivation.
    pub fn constant(&mut self, x: f64) -> Id {
        // Folding can overflow; emission refuses such a graph (see `has_non_finite`).
        self.intern(Node::Const(bits(x)))
    }

    /// Zero.
    pub fn zero(&mut self) -> Id {
        self.constant(0.0)
    }

    /// One.
    pub fn one(&mut self) -> Id {
        self.constant(1.0)
    }

    /// A leaf symbol.
    pub fn symbol(&mut self, s: Symbol) -> Id {
        self.intern(Node::Symbol(s))
    }

    /// The value of a constant node, or `None` for any other node.
    pub fn as_constant(&self, id: Id) -> Option<f64> {
        match self.node(id) {
            Node::Const(b) => Some(value(*b)),
            _ => None,
        }
    }

    /// True when `id` is the constant zero.
    pub fn is_zero(&self, id: Id) -> bool {
        self.as_constant(id) == Some(0.0)
    }

    /// `Σ coefficient·term`, canonicalized.
    pub fn linear_combination(&mut self, items: &[(Id, f64)]) -> Id {
        let mut constant = 0.0;
        let mut terms: Vec<(Id, f64)> = Vec::with_capacity(items.len());
        for &(id, c) in items {
            self.collect_term(id, c, &mut constant, &mut terms);
        }
        self.finish_sum(constant, terms)
    }

    fn collect_term(&mut self, id: Id, c: f64, constant: &mut f64, terms: &mut Vec<(Id, f64)>) {
        if c == 0.0 {
            return;
        }
        match self.node(id) {
            Node::Const(b) => *constant += c * value(*b),
            Node::Sum {
                constant: k,
                terms: ts,
            } if ts.len() <= 1 => {
                *constant += c * value(*k);
                terms.extend(ts.iter().map(|&(t, ct)| (t, c * value(ct))));
            }
            Node::Product {
                coefficient,
                factors,
            } if value(*coefficient) != 1.0 => {
                let scaled = c * value(*coefficient);
                let unit = match factors.as_slice() {
                    [(base, 1)] => *base,
                    _ => {
                        let factors = factors.clone();
                        self.intern(Node::Product {
                            coefficient: bits(1.0),
                            factors,
                        })
                    }
                };
                terms.push((unit, scaled));
            }
            _ => terms.push((id, c)),
        }
    }

    fn finish_sum(&mut self, constant: f64, mut terms: Vec<(Id, f64)>) -> Id {
        terms.sort_by_key(|&(t, _)| t);
        let mut merged: Vec<(Id, f64)> = Vec::with_capacity(terms.len());
        for (t, c) in terms {
            match merged.last_mut() {
                Some((last, lc)) if *last == t => *lc += c,
                _ => merged.push((t, c)),
            }
        }
        merged.retain(|&(_, c)| c != 0.0);
        match merged.as_slice() {
            [] => self.constant(constant),
            [(t, c)] if constant == 0.0 => self.scale(*t, *c),
            _ => {
                // A term scaled by |c| != 1 is kept as its own product node, so that a scaled
                // term used in several sums is multiplied once and shared, not once per sum.
                let terms = merged
                    .into_iter()
                    .map(|(t, c)| {
                        let unit_sign = if c.abs() == 1.0 {
                            (t, c)
                        } else {
                            (self.scale(t, c.abs()), c.signum())
                        };
                        (unit_sign.0, bits(unit_sign.1))
                    })
                    .collect();
                self.intern(Node::Sum {
                    constant: bits(constant),
                    terms,
                })
            }
        }
    }

    /// `a + b`.
    pub fn add(&mut self, a: Id, b: Id) -> Id {
        self.linear_combination(&[(a, 1.0), (b, 1.0)])
    }

    /// `a - b`.
    pub fn sub(&mut self, a: Id, b: Id) -> Id {
        self.linear_combination(&[(a, 1.0), (b, -1.0)])
    }

    /// `Σ items`.
    pub fn sum(&mut self, items: &[Id]) -> Id {
        let weighted: Vec<(Id, f64)> = items.iter().map(|&i| (i, 1.0)).collect();
        self.linear_combination(&weighted)
    }

    /// `-a`.
    pub fn neg(&mut self, a: Id) -> Id {
        self.scale(a, -1.0)
    }

    /// `c · a`.
    pub fn scale(&mut self, a: Id, c: f64) -> Id {
        self.power_product(c, &[(a, 1)])
    }

    /// `a · b`.
    pub fn mul(&mut self, a: Id, b: Id) -> Id {
        self.power_product(1.0, &[(a, 1), (b, 1)])
    }

    /// `Π items`.
    pub fn product(&mut self, items: &[Id]) -> Id {
        let factors: Vec<(Id, i32)> = items.iter().map(|&i| (i, 1)).collect();
        self.power_product(1.0, &factors)
    }

    /// `a^n` for an integer `n`.
    pub fn pow(&mut self, a: Id, n: i32) -> Id {
        self.power_product(1.0, &[(a, n)])
    }

    /// `coefficient · Π base^exponent`, canonicalized.
    pub fn power_product(&mut self, coefficient: f64, items: &[(Id, i32)]) -> Id {
        let mut coefficient = coefficient;
        let mut factors: Vec<(Id, i32)> = Vec::with_capacity(items.len());
        for &(id, e) in items {
            if e == 0 {
                continue;
            }
            match self.node(id) {
                Node::Const(b) => coefficient *= value(*b).powi(e),
                Node::Product {
                    coefficient: k,
                    factors: fs,
                } if fs.len() <= FLATTENED_PRODUCT => {
                    coefficient *= value(*k).powi(e);
                    factors.extend(fs.iter().map(|&(f, fe)| (f, fe * e)));
                }
                Node::Product {
                    coefficient: k,
                    factors: fs,
                } => {
                    coefficient *= value(*k).powi(e);
                    let fs = fs.clone();
                    let unit = self.intern(Node::Product {
                        coefficient: bits(1.0),
                        factors: fs,
                    });
                    factors.push((unit, e));
                }
                _ => factors.push((id, e)),
            }
        }
        self.finish_product(coefficient, factors)
    }

    fn finish_product(&mut self, coefficient: f64, mut factors: Vec<(Id, i32)>) -> Id {
        if coefficient == 0.0 {
            return self.zero();
        }
        factors.sort_by_key(|&(f, _)| f);
        let mut merged: Vec<(Id, i32)> = Vec::with_capacity(factors.len());
        for (f, e) in factors {
            match merged.last_mut() {
                Some((last, le)) if *last == f => *le += e,
                _ => merged.push((f, e)),
            }
        }
        merged.retain(|&(_, e)| e != 0);
        if merged.is_empty() {
            return self.constant(coefficient);
        }
        if coefficient == 1.0 && merged.as_slice() == [(merged[0].0, 1)] {
            return merged[0].0;
        }
        self.intern(Node::Product {
            coefficient: bits(coefficient),
            factors: merged,
        })
    }

    /// `sin(a)`, folded for constants.
    pub fn sin(&mut self, a: Id) -> Id {
        match self.as_constant(a) {
            Some(x) => self.constant(x.sin()),
            None => self.intern(Node::Sin(a)),
        }
    }

    /// `cos(a)`, folded for constants.
    pub fn cos(&mut self, a: Id) -> Id {
        match self.as_constant(a) {
            Some(x) => self.constant(x.cos()),
            None => self.intern(Node::Cos(a)),
        }
    }

    /// `tanh(a)`, folded for constants.
    pub fn tanh(&mut self, a: Id) -> Id {
        match self.as_constant(a) {
            Some(x) => self.constant(x.tanh()),
            None => self.intern(Node::Tanh(a)),
        }
    }

    /// Whether any constant or coefficient of the arena is not finite (a value overflowed while
    /// folding constants); such a graph cannot be written as Rust literals.
    pub fn has_non_finite(&self) -> bool {
        self.nodes.iter().any(|n| match n {
            Node::Const(b) => !value(*b).is_finite(),
            Node::Sum { constant, terms } => {
                !value(*constant).is_finite() || terms.iter().any(|&(_, c)| !value(c).is_finite())
            }
            Node::Product { coefficient, .. } => !value(*coefficient).is_finite(),
            _ => false,
        })
    }

    /// The operands of a node, in id order.
    pub fn operands(&self, id: Id) -> Vec<Id> {
        match self.node(id) {
            Node::Const(_) | Node::Symbol(_) => Vec::new(),
            Node::Sum { terms, .. } => terms.iter().map(|&(t, _)| t).collect(),
            Node::Product { factors, .. } => factors.iter().map(|&(f, _)| f).collect(),
            Node::Sin(a) | Node::Cos(a) | Node::Tanh(a) => vec![*a],
        }
    }

    /// The node `node` if the arena holds it.
    pub fn find(&self, node: &Node) -> Option<Id> {
        self.lookup.get(node).copied()
    }

    /// Calls `f` with every operand of a node, in id order, without collecting them.
    pub fn for_each_operand(&self, id: Id, mut f: impl FnMut(Id)) {
        match self.node(id) {
            Node::Const(_) | Node::Symbol(_) => {}
            Node::Sum { terms, .. } => terms.iter().for_each(|&(t, _)| f(t)),
            Node::Product { factors, .. } => factors.iter().for_each(|&(b, _)| f(b)),
            Node::Sin(a) | Node::Cos(a) | Node::Tanh(a) => f(*a),
        }
    }

    /// `roots` with every symbol for which `value` gives a number replaced by that constant,
    /// rebuilt through the canonical constructors (so constants fold and structural zeros
    /// propagate). Iterative, in id order: operands always come before what uses them.
    pub fn substitute(&mut self, roots: &[Id], value: &dyn Fn(Symbol) -> Option<f64>) -> Vec<Id> {
        let mut reachable = std::collections::HashSet::new();
        let mut stack: Vec<Id> = roots.to_vec();
        while let Some(id) = stack.pop() {
            if reachable.insert(id) {
                self.for_each_operand(id, |o| stack.push(o));
            }
        }
        let mut order: Vec<Id> = reachable.into_iter().collect();
        order.sort_unstable();
        let mut new: HashMap<Id, Id> = HashMap::default();
        for id in order {
            let rebuilt = match self.node(id).clone() {
                Node::Const(_) => id,
                Node::Symbol(s) => match value(s) {
                    Some(x) => self.constant(x),
                    None => id,
                },
                Node::Sum { constant, terms } => {
                    let mut items: Vec<(Id, f64)> = terms
                        .iter()
                        .map(|&(t, c)| (new[&t], self::value(c)))
                        .collect();
                    items.push((self.constant(self::value(constant)), 1.0));
                    self.linear_combination(&items)
                }
                Node::Product {
                    coefficient,
                    factors,
                } => {
                    let items: Vec<(Id, i32)> =
                        factors.iter().map(|&(b, e)| (new[&b], e)).collect();
                    self.power_product(self::value(coefficient), &items)
                }
                Node::Sin(a) => self.sin(new[&a]),
                Node::Cos(a) => self.cos(new[&a]),
                Node::Tanh(a) => self.tanh(new[&a]),
            };
            new.insert(id, rebuilt);
        }
        roots.iter().map(|r| new[r]).collect()
    }

    /// Evaluates `id` numerically, with `leaf` giving the value of every symbol.
    pub fn eval(&self, id: Id, leaf: &dyn Fn(Symbol) -> f64) -> f64 {
        let mut cache: HashMap<Id, f64> = HashMap::default();
        self.eval_cached(id, leaf, &mut cache)
    }

    /// Evaluates every node of the arena at once, in id order (operands come first), with
    /// `leaf` giving the value of every symbol: `values[id.index()]`. Iterative, so the depth
    /// of an expression never meets the stack.
    pub fn eval_all(&self, leaf: &dyn Fn(Symbol) -> f64) -> Vec<f64> {
        let mut values: Vec<f64> = Vec::with_capacity(self.len());
        for node in &self.nodes {
            let v = match node {
                Node::Const(b) => value(*b),
                Node::Symbol(s) => leaf(*s),
                Node::Sum { constant, terms } => {
                    terms.iter().fold(value(*constant), |acc, &(t, c)| {
                        acc + value(c) * values[t.index()]
                    })
                }
                Node::Product {
                    coefficient,
                    factors,
                } => factors.iter().fold(value(*coefficient), |acc, &(f, e)| {
                    // Nearly every exponent is 1; `powi` is a call.
                    let x = values[f.index()];
                    acc * if e == 1 { x } else { x.powi(e) }
                }),
                Node::Sin(a) => values[a.index()].sin(),
                Node::Cos(a) => values[a.index()].cos(),
                Node::Tanh(a) => values[a.index()].tanh(),
            };
            values.push(v);
        }
        values
    }

    fn eval_cached(
        &self,
        id: Id,
        leaf: &dyn Fn(Symbol) -> f64,
        cache: &mut HashMap<Id, f64>,
    ) -> f64 {
        if let Some(&v) = cache.get(&id) {
            return v;
        }
        let v = match self.node(id) {
            Node::Const(b) => value(*b),
            Node::Symbol(s) => leaf(*s),
            Node::Sum { constant, terms } => terms.iter().fold(value(*constant), |acc, &(t, c)| {
                acc + value(c) * self.eval_cached(t, leaf, cache)
            }),
            Node::Product {
                coefficient,
                factors,
            } => factors.iter().fold(value(*coefficient), |acc, &(f, e)| {
                acc * self.eval_cached(f, leaf, cache).powi(e)
            }),
            Node::Sin(a) => self.eval_cached(*a, leaf, cache).sin(),
            Node::Cos(a) => self.eval_cached(*a, leaf, cache).cos(),
            Node::Tanh(a) => self.eval_cached(*a, leaf, cache).tanh(),
        };
        cache.insert(id, v);
        v
    }

    /// The numeric value of a sum's constant or coefficient bits, for readers of [`Node`].
    pub fn number(b: u64) -> f64 {
        value(b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leaf(s: Symbol) -> f64 {
        match s {
            Symbol::Coordinate(i) => 0.3 + i as f64,
            Symbol::Speed(i) => -0.7 + 0.5 * i as f64,
            _ => 1.5,
        }
    }

    #[test]
    fn substituting_a_symbol_folds_what_it_reaches_and_keeps_the_value() {
        let mut a = Arena::new();
        let q = a.symbol(Symbol::Coordinate(0));
        let p = a.symbol(Symbol::Param(0));
        let s = a.sin(q);
        let ps = a.mul(p, s);
        let e = a.linear_combination(&[(ps, 2.0), (p, -1.0), (q, 1.0)]);
        let root = a.tanh(e);
        let [baked] = a.substitute(&[root], &|s| (s == Symbol::Param(0)).then_some(1.5))[..] else {
            panic!("one root")
        };
        let at = |value: f64| {
            move |s: Symbol| match s {
                Symbol::Param(_) => value,
                other => leaf(other),
            }
        };
        // Whatever the parameter holds now, the baked expression has its value 1.5.
        assert_eq!(a.eval(baked, &at(99.0)), a.eval(root, &at(1.5)));
        // The parameter is gone; a zero folds its product away.
        let zero = a.substitute(&[ps], &|s| matches!(s, Symbol::Param(_)).then_some(0.0));
        assert!(a.is_zero(zero[0]));
    }

    #[test]
    fn same_node_twice_is_the_same_id() {
        let mut a = Arena::new();
        let x = a.symbol(Symbol::Coordinate(0));
        let y = a.symbol(Symbol::Coordinate(1));
        let s1 = a.add(x, y);
        let s2 = a.add(y, x);
        assert_eq!(s1, s2);
        let p1 = a.mul(s1, x);
        let p2 = a.mul(x, s2);
        assert_eq!(p1, p2);
    }

    #[test]
    fn like_terms_merge_and_cancel() {
        let mut a = Arena::new();
        let x = a.symbol(Symbol::Coordinate(0));
        let c = a.cos(x);
        let two_c = a.scale(c, 2.0);
        let s = a.sub(two_c, c);
        assert_eq!(s, c);
        let z = a.sub(s, c);
        assert!(a.is_zero(z));
    }

    #[test]
    fn zeros_and_ones_vanish() {
        let mut a = Arena::new();
        let x = a.symbol(Symbol::Speed(2));
        let zero = a.zero();
        let one = a.one();
        let sum = a.add(x, zero);
        assert_eq!(sum, x);
        let product = a.mul(x, one);
        assert_eq!(product, x);
        let product = a.mul(x, zero);
        assert!(a.is_zero(product));
    }

    #[test]
    fn powers_merge() {
        let mut a = Arena::new();
        let x = a.symbol(Symbol::Coordinate(0));
        let xx = a.mul(x, x);
        let square = a.pow(x, 2);
        assert_eq!(xx, square);
        let inv = a.pow(x, -1);
        let back = a.mul(xx, inv);
        assert_eq!(back, x);
    }

    #[test]
    fn scaled_products_share_their_unit_product_in_sums() {
        let mut a = Arena::new();
        let x = a.symbol(Symbol::Coordinate(0));
        let y = a.symbol(Symbol::Coordinate(1));
        let xy = a.mul(x, y);
        let three_xy = a.scale(xy, 3.0);
        let s = a.sub(three_xy, xy);
        let two_xy = a.scale(xy, 2.0);
        assert_eq!(s, two_xy);
    }

    #[test]
    fn evaluation_follows_the_algebra() {
        let mut a = Arena::new();
        let x = a.symbol(Symbol::Coordinate(0));
        let y = a.symbol(Symbol::Speed(1));
        let s = a.sin(x);
        let e = a.power_product(2.5, &[(s, 2), (y, 1)]);
        let e = a.linear_combination(&[(e, 1.0), (x, -3.0)]);
        let want = 2.5 * 0.3f64.sin().powi(2) * -0.2 - 3.0 * 0.3;
        assert!((a.eval(e, &leaf) - want).abs() < 1e-15);
    }
}
