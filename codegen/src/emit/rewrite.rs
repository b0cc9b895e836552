//! How a function writes some nodes other than as themselves, to reuse what it computes anyway:
//! a scaled product as a multiple of the product, a sum as the negation of a sum, and the
//! pairs of factors and terms that several products and sums share ([`super::pairs`]).

use rustc_hash::FxHashMap as HashMap;

use super::pairs::{Shared, Slot, share_factors, share_terms};
use crate::expr::{Arena, Id, Node};

/// The rewrites of one function's nodes.
#[derive(Default)]
pub(super) struct Rewrites {
    /// `k · Π f` written as `k * u` where the function also computes `u = Π f` (earlier): one
    /// multiplication instead of one per factor. Maps the scaled node to `u`.
    pub(super) scaled: HashMap<Id, Id>,
    /// `-S` written as the negation of `S` where the function computes `S` (earlier). Maps the
    /// negated sum to `S`.
    pub(super) negated: HashMap<Id, Id>,
    /// Pairs of factors shared by several products.
    pub(super) factors: Shared<Id>,
    /// Pairs of unit terms shared by several sums.
    pub(super) terms: Shared<(Id, bool)>,
}

/// A shared pair, by kind and index.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(super) enum PairRef {
    /// `a * b`.
    Factor(usize),
    /// `a + b` or `a - b`.
    Term(usize),
}

/// For every node of the arena, the nodes that could stand in for it in any function: the
/// unit product `Π f` of a scaled product `k · Π f`, the sum `S` of a negated sum `-S`. Found
/// once for all functions (each lookup builds and hashes a node); each function then keeps
/// those it computes earlier.
pub(super) struct Alternatives {
    unit: Vec<Option<Id>>,
    negated: Vec<Option<Id>>,
}

impl Alternatives {
    pub(super) fn of(arena: &Arena) -> Alternatives {
        let ids = (0..arena.len()).map(Id::from_index);
        Alternatives {
            unit: ids.clone().map(|id| unit_product(arena, id)).collect(),
            negated: ids.map(|id| negation(arena, id)).collect(),
        }
    }
}

impl Rewrites {
    /// The rewrites for a function that evaluates `reachable` (ascending ids).
    pub(super) fn find(arena: &Arena, reachable: &[Id], alternatives: &Alternatives) -> Rewrites {
        let mut in_plan = vec![false; arena.len()];
        for &id in reachable {
            in_plan[id.index()] = true;
        }
        // Only what the function computes before the node can stand in for it.
        let earlier = |other: Id, id: Id| in_plan[other.index()] && other < id;
        let mut rewrites = Rewrites::default();
        for &id in reachable {
            let unit = alternatives.unit[id.index()];
            if let Some(unit) = unit.filter(|&u| earlier(u, id)) {
                rewrites.scaled.insert(id, unit);
            } else if let Some(base) = alternatives.negated[id.index()].filter(|&b| earlier(b, id))
            {
                rewrites.negated.insert(id, base);
            }
        }
        let kept =
            |id: &&Id| !rewrites.scaled.contains_key(id) && !rewrites.negated.contains_key(id);
        let products: Vec<Id> = reachable
            .iter()
            .filter(kept)
            .filter(|id| matches!(arena.node(**id), Node::Product { .. }))
            .copied()
            .collect();
        let sums: Vec<Id> = reachable
            .iter()
            .filter(kept)
            .filter(|id| matches!(arena.node(**id), Node::Sum { .. }))
            .copied()
            .collect();
        rewrites.factors = share_factors(arena, &products);
        rewrites.terms = share_terms(arena, &sums);
        rewrites
    }

    /// The nodes `id` reads as it is written, once per time it writes them (a squared factor
    /// twice); shared pairs are not nodes and not listed.
    pub(super) fn written_operands(&self, arena: &Arena, id: Id) -> Vec<Id> {
        if let Some(&unit) = self.scaled.get(&id) {
            return vec![unit];
        }
        if let Some(&base) = self.negated.get(&id) {
            return vec![base];
        }
        let mut written = Vec::new();
        match arena.node(id) {
            Node::Product { factors, .. } => {
                if let Some(list) = self.factors.lists.get(&id) {
                    written.extend(list.iter().filter_map(|s| match s {
                        Slot::Item(x) => Some(*x),
                        Slot::Pair { .. } => None,
                    }));
                    written.extend(factors.iter().filter(|f| f.1 < 0).map(|f| f.0));
                } else {
                    for &(b, e) in factors {
                        written.extend(std::iter::repeat_n(b, e.unsigned_abs() as usize));
                    }
                }
            }
            Node::Sum { terms, .. } => match self.terms.lists.get(&id) {
                Some(list) => {
                    let non_unit = terms.iter().filter(|t| Arena::number(t.1).abs() != 1.0);
                    written.extend(non_unit.map(|t| t.0));
                    written.extend(list.iter().filter_map(|s| match s {
                        Slot::Item((x, _)) => Some(*x),
                        Slot::Pair { .. } => None,
                    }));
                }
                None => written.extend(terms.iter().map(|t| t.0)),
            },
            _ => arena.for_each_operand(id, |op| written.push(op)),
        }
        written
    }

    /// The shared pairs `id` is written with.
    pub(super) fn pairs_of(&self, id: Id) -> Vec<PairRef> {
        let factor_pairs = self.factors.lists.get(&id).into_iter().flatten();
        let term_pairs = self.terms.lists.get(&id).into_iter().flatten();
        let mut pairs: Vec<PairRef> = factor_pairs
            .filter_map(|s| match s {
                Slot::Pair { index, .. } => Some(PairRef::Factor(*index)),
                Slot::Item(_) => None,
            })
            .collect();
        pairs.extend(term_pairs.filter_map(|s| match s {
            Slot::Pair { index, .. } => Some(PairRef::Term(*index)),
            Slot::Item(_) => None,
        }));
        pairs
    }

    /// Every shared pair with its two nodes.
    pub(super) fn all_pairs(&self) -> Vec<(PairRef, Id, Id)> {
        let factors = self.factors.pairs.iter().enumerate();
        let terms = self.terms.pairs.iter().enumerate();
        factors
            .map(|(k, &(a, b))| (PairRef::Factor(k), a, b))
            .chain(terms.map(|(k, &(a, b, _))| (PairRef::Term(k), a, b)))
            .collect()
    }
}

/// For `k · Π f` with `|k| != 1` and at least two factors, the node `Π f` when the arena has it.
fn unit_product(arena: &Arena, id: Id) -> Option<Id> {
    let Node::Product {
        coefficient,
        factors,
    } = arena.node(id)
    else {
        return None;
    };
    let factor_count: u32 = factors.iter().map(|f| f.1.unsigned_abs()).sum();
    if Arena::number(*coefficient).abs() == 1.0 || factor_count < 2 {
        return None;
    }
    arena.find(&Node::Product {
        coefficient: 1f64.to_bits(),
        factors: factors.clone(),
    })
}

/// For a sum `S`, the node `-S` when the arena has it.
fn negation(arena: &Arena, id: Id) -> Option<Id> {
    let Node::Sum { constant, terms } = arena.node(id) else {
        return None;
    };
    let flip = |b: u64| (-Arena::number(b)).to_bits();
    let constant = if Arena::number(*constant) == 0.0 {
        *constant
    } else {
        flip(*constant)
    };
    arena.find(&Node::Sum {
        constant,
        terms: terms.iter().map(|&(t, c)| (t, flip(c))).collect(),
    })
}
