//! Products that share two factors compute the pair once.
//!
//! The engine flattens small products into the products that use them (so like factors merge),
//! which loses the sharing of a pair such as `c_roll * s_pitch` across the many products that
//! contain it. Here, per function, the pair of factors that the most products have in common is
//! given a temporary of its own, and again while a pair is shared by two products or more
//! (greedy, as in common-subexpression elimination of sums). Each use saves one multiplication.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use rustc_hash::FxHashMap as HashMap;

use crate::expr::{Arena, Id, Node};

/// A factor of a product as it is written: a node, or one of the shared pairs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(super) enum Factor {
    /// A node of the arena.
    Node(Id),
    /// The shared pair with this index.
    Pair(usize),
}

/// The shared pairs of one function.
#[derive(Default)]
pub(super) struct SharedPairs {
    /// Each pair `(a, b)`, `a <= b`.
    pub(super) pairs: Vec<(Id, Id)>,
    /// For every product that uses a pair: its numerator factors as written, one entry per
    /// power.
    pub(super) factors: HashMap<Id, Vec<Factor>>,
}

/// Finds the shared pairs among the numerators of `products` (product nodes).
///
/// Pair counts are kept up to date as pairs are taken (taking one only ever lowers the counts of
/// others), and the most shared pair is found through a heap whose stale entries are refreshed
/// when they come up.
pub(super) fn share(arena: &Arena, products: &[Id]) -> SharedPairs {
    let mut lists: Vec<(Id, Vec<Factor>)> = products
        .iter()
        .map(|&p| (p, numerator(arena, p)))
        .filter(|(_, list)| list.len() >= 2)
        .collect();
    let mut counts: HashMap<(Id, Id), usize> = HashMap::default();
    let mut members: HashMap<(Id, Id), Vec<usize>> = HashMap::default();
    for (index, (_, list)) in lists.iter().enumerate() {
        for pair in distinct_pairs(list) {
            *counts.entry(pair).or_default() += 1;
            members.entry(pair).or_default().push(index);
        }
    }
    // Max count first; among equal counts the smallest pair, so every run chooses the same.
    let mut heap: BinaryHeap<(usize, Reverse<(Id, Id)>)> = counts
        .iter()
        .filter(|&(_, &n)| n >= 2)
        .map(|(&pair, &n)| (n, Reverse(pair)))
        .collect();
    let mut shared = SharedPairs::default();
    let mut changed = vec![false; lists.len()];
    while let Some((n, Reverse(pair))) = heap.pop() {
        let current = counts[&pair];
        if current != n {
            if current >= 2 {
                heap.push((current, Reverse(pair)));
            }
            continue;
        }
        let k = shared.pairs.len();
        shared.pairs.push(pair);
        for &index in &members[&pair] {
            let list = &mut lists[index].1;
            let before = distinct_pairs(list);
            if !take(list, pair.0, pair.1) {
                continue;
            }
            list.push(Factor::Pair(k));
            list.sort();
            changed[index] = true;
            let after = distinct_pairs(list);
            for gone in before.iter().filter(|p| !after.contains(p)) {
                if let Some(c) = counts.get_mut(gone) {
                    *c -= 1;
                }
            }
        }
    }
    for ((product, list), changed) in lists.into_iter().zip(changed) {
        if changed {
            shared.factors.insert(product, list);
        }
    }
    shared
}

/// The distinct pairs `(a, b)`, `a <= b`, of the nodes of `list`.
fn distinct_pairs(list: &[Factor]) -> Vec<(Id, Id)> {
    let nodes: Vec<Id> = list
        .iter()
        .filter_map(|f| match f {
            Factor::Node(id) => Some(*id),
            Factor::Pair(_) => None,
        })
        .collect();
    let mut pairs = Vec::new();
    for i in 0..nodes.len() {
        for j in i + 1..nodes.len() {
            let pair = (nodes[i].min(nodes[j]), nodes[i].max(nodes[j]));
            if !pairs.contains(&pair) {
                pairs.push(pair);
            }
        }
    }
    pairs
}

/// The numerator of a product, one entry per power.
fn numerator(arena: &Arena, product: Id) -> Vec<Factor> {
    let Node::Product { factors, .. } = arena.node(product) else {
        return Vec::new();
    };
    let mut list = Vec::new();
    for &(base, e) in factors.iter().filter(|f| f.1 > 0) {
        list.extend(std::iter::repeat_n(Factor::Node(base), e as usize));
    }
    list
}

/// Removes one `a` and one `b` from `list` when it has both (two `a` when `a == b`).
fn take(list: &mut Vec<Factor>, a: Id, b: Id) -> bool {
    let Some(i) = list.iter().position(|&f| f == Factor::Node(a)) else {
        return false;
    };
    let j = list
        .iter()
        .enumerate()
        .position(|(k, &f)| k != i && f == Factor::Node(b));
    let Some(j) = j else {
        return false;
    };
    let (first, second) = (i.max(j), i.min(j));
    list.remove(first);
    list.remove(second);
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::Symbol;

    #[test]
    fn a_pair_in_three_products_is_shared_and_one_in_a_single_product_is_not() {
        let mut arena = Arena::new();
        let [a, b, c, d, e] = [0, 1, 2, 3, 4].map(|i| arena.symbol(Symbol::Coordinate(i)));
        let p1 = arena.product(&[a, b, c]);
        let p2 = arena.product(&[a, b, d]);
        let p3 = arena.power_product(2.0, &[(a, 1), (b, 1), (e, 2)]);
        let lonely = arena.product(&[c, d, e]);
        let shared = share(&arena, &[p1, p2, p3, lonely]);
        assert_eq!(shared.pairs, vec![(a, b)]);
        assert_eq!(shared.factors[&p1], vec![Factor::Node(c), Factor::Pair(0)]);
        assert_eq!(
            shared.factors[&p3],
            vec![Factor::Node(e), Factor::Node(e), Factor::Pair(0)]
        );
        assert!(!shared.factors.contains_key(&lonely));
    }
}
