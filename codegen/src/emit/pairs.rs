//! Products that share two factors, and sums that share two terms, compute the pair once.
//!
//! The engine flattens small products into the products that use them (so like factors merge),
//! which loses the sharing of a pair such as `c_roll * s_pitch` across the many products that
//! contain it; sums meet the same with pairs of terms such as `t45 - t46`. Here, per function,
//! the pair that the most products (or sums) have in common is given a temporary of its own,
//! and again while a pair is shared by two or more (greedy, as in common-subexpression
//! elimination). Each further use saves one multiplication (or addition).

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::hash::Hash;

use rustc_hash::FxHashMap as HashMap;

use crate::expr::{Arena, Id, Node};

/// What the lists are made of: factors of products (a node) or unit terms of sums (a node
/// and whether it is subtracted).
pub(super) trait Item: Copy + Ord {
    /// What names a pair: the same for every list that can share it.
    type Key: Copy + Ord + Hash;
    /// The pair that `self` and `other` form, and whether a list holding them takes it negated.
    fn pair(self, other: Self) -> (Self::Key, bool);
    /// The node of the item.
    fn node(self) -> Id;
    /// The nodes of the two items that form `key`.
    fn nodes(key: Self::Key) -> (Id, Id);
}

/// A factor: the pair `(a, b)`, `a <= b`, is `a * b`.
impl Item for Id {
    type Key = (Id, Id);
    fn pair(self, other: Id) -> ((Id, Id), bool) {
        ((self.min(other), self.max(other)), false)
    }
    fn node(self) -> Id {
        self
    }
    fn nodes(key: (Id, Id)) -> (Id, Id) {
        key
    }
}

/// A unit term `±node`: the pair `(a, b, minus)`, `a < b`, is `a + b` or, with `minus`,
/// `a - b`; a sum where `a` is subtracted takes it negated.
impl Item for (Id, bool) {
    type Key = (Id, Id, bool);
    fn pair(self, other: Self) -> ((Id, Id, bool), bool) {
        let (x, y) = if self.0 <= other.0 {
            (self, other)
        } else {
            (other, self)
        };
        ((x.0, y.0, x.1 != y.1), x.1)
    }
    fn node(self) -> Id {
        self.0
    }
    fn nodes(key: (Id, Id, bool)) -> (Id, Id) {
        (key.0, key.1)
    }
}

/// An entry of a list as it is written: one of its items, or a shared pair.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(super) enum Slot<T> {
    /// An item of the original list.
    Item(T),
    /// The shared pair with this index, negated or not.
    Pair {
        /// Index into [`Shared::pairs`].
        index: usize,
        /// Whether the list takes the pair's negation.
        negated: bool,
    },
}

/// The shared pairs of one function.
pub(super) struct Shared<T: Item> {
    /// Each pair, by its key.
    pub(super) pairs: Vec<T::Key>,
    /// For every node whose list uses a pair: the list as written.
    pub(super) lists: HashMap<Id, Vec<Slot<T>>>,
}

impl<T: Item> Default for Shared<T> {
    fn default() -> Self {
        Shared {
            pairs: Vec::new(),
            lists: HashMap::default(),
        }
    }
}

/// The shared pairs among the numerators of `products` (product nodes).
pub(super) fn share_factors(arena: &Arena, products: &[Id]) -> Shared<Id> {
    let lists = products.iter().map(|&p| {
        let Node::Product { factors, .. } = arena.node(p) else {
            return (p, Vec::new());
        };
        let mut list = Vec::new();
        for &(base, e) in factors.iter().filter(|f| f.1 > 0) {
            list.extend(std::iter::repeat_n(Slot::Item(base), e as usize));
        }
        (p, list)
    });
    share(lists.collect())
}

/// The shared pairs among the unit terms (coefficient ±1) of `sums` (sum nodes).
pub(super) fn share_terms(arena: &Arena, sums: &[Id]) -> Shared<(Id, bool)> {
    let lists = sums.iter().map(|&s| {
        let Node::Sum { terms, .. } = arena.node(s) else {
            return (s, Vec::new());
        };
        let list = terms
            .iter()
            .map(|&(t, c)| (t, Arena::number(c)))
            .filter(|(_, c)| c.abs() == 1.0)
            .map(|(t, c)| Slot::Item((t, c < 0.0)))
            .collect();
        (s, list)
    });
    share(lists.collect())
}

/// The longest list that takes part in the sharing. A list of `k` items forms `k (k - 1) / 2`
/// pairs, so one sum of 900 terms (the composite inertias of a 300-coordinate tree) counts
/// 400 000 of them in every function that has it; lists that long are left as they are. The
/// real robots' longest lists are under 100 items (PR2's 89), well within.
const LONGEST_LIST: usize = 128;

/// Greedy sharing over `lists`. Pair counts are kept up to date as pairs are taken (taking one
/// only ever lowers the counts of others), and the most shared pair comes from a heap whose
/// stale entries are refreshed when they come up; ties go to the smallest key, so every run
/// chooses the same.
fn share<T: Item>(lists: Vec<(Id, Vec<Slot<T>>)>) -> Shared<T> {
    let mut lists: Vec<(Id, Vec<Slot<T>>)> = lists
        .into_iter()
        .filter(|(_, l)| (2..=LONGEST_LIST).contains(&l.len()))
        .collect();
    let mut counts: HashMap<T::Key, usize> = HashMap::default();
    let mut members: HashMap<T::Key, Vec<usize>> = HashMap::default();
    for (index, (_, list)) in lists.iter().enumerate() {
        for key in distinct_pairs(list) {
            *counts.entry(key).or_default() += 1;
            members.entry(key).or_default().push(index);
        }
    }
    let mut heap: BinaryHeap<(usize, Reverse<T::Key>)> = counts
        .iter()
        .filter(|&(_, &n)| n >= 2)
        .map(|(&key, &n)| (n, Reverse(key)))
        .collect();
    let mut shared = Shared::default();
    let mut changed = vec![false; lists.len()];
    while let Some((n, Reverse(key))) = heap.pop() {
        let current = counts[&key];
        if current != n {
            if current >= 2 {
                heap.push((current, Reverse(key)));
            }
            continue;
        }
        let index = shared.pairs.len();
        shared.pairs.push(key);
        for &member in &members[&key] {
            let list = &mut lists[member].1;
            let Some((negated, x, y)) = take(list, key) else {
                continue;
            };
            list.push(Slot::Pair { index, negated });
            list.sort();
            changed[member] = true;
            for gone in gone_pairs(list, x, y) {
                if let Some(c) = counts.get_mut(&gone) {
                    *c -= 1;
                }
            }
        }
    }
    for ((node, list), changed) in lists.into_iter().zip(changed) {
        if changed {
            shared.lists.insert(node, list);
        }
    }
    shared
}

/// The items of a list, without its pairs.
fn items<T: Item>(list: &[Slot<T>]) -> Vec<T> {
    list.iter()
        .filter_map(|s| match s {
            Slot::Item(x) => Some(*x),
            Slot::Pair { .. } => None,
        })
        .collect()
}

/// The distinct pairs the items of `list` form, in order.
fn distinct_pairs<T: Item>(list: &[Slot<T>]) -> Vec<T::Key> {
    let items = items(list);
    let mut keys = Vec::with_capacity(items.len() * items.len().saturating_sub(1) / 2);
    for i in 0..items.len() {
        for j in i + 1..items.len() {
            keys.push(items[i].pair(items[j]).0);
        }
    }
    keys.sort_unstable();
    keys.dedup();
    keys
}

/// The pairs that `list`, from which the items `x` and `y` were just taken, can no longer form:
/// only a pair of `x` or `y` with another item can be gone, and it is unless the items left
/// form it again (another copy of a repeated factor).
fn gone_pairs<T: Item>(list: &[Slot<T>], x: T, y: T) -> Vec<T::Key> {
    let left = items(list);
    let mut candidates: Vec<T::Key> = vec![x.pair(y).0];
    for &z in &left {
        candidates.push(x.pair(z).0);
        candidates.push(y.pair(z).0);
    }
    candidates.sort_unstable();
    candidates.dedup();
    candidates.retain(|&key| !forms(&left, key));
    candidates
}

/// Whether two of `items` form `key`.
fn forms<T: Item>(items: &[T], key: T::Key) -> bool {
    let (a, b) = T::nodes(key);
    let with = |node: Id| {
        items
            .iter()
            .enumerate()
            .filter(move |(_, t)| t.node() == node)
    };
    with(a).any(|(i, &u)| with(b).any(|(j, &v)| i != j && u.pair(v).0 == key))
}

/// Removes two items that form `key` from `list`: whether the list takes the pair negated, and
/// the two items.
fn take<T: Item>(list: &mut Vec<Slot<T>>, key: T::Key) -> Option<(bool, T, T)> {
    for i in 0..list.len() {
        let Slot::Item(x) = list[i] else { continue };
        for j in i + 1..list.len() {
            let Slot::Item(y) = list[j] else { continue };
            let (k, negated) = x.pair(y);
            if k == key {
                list.remove(j);
                list.remove(i);
                return Some((negated, x, y));
            }
        }
    }
    None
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
        let shared = share_factors(&arena, &[p1, p2, p3, lonely]);
        assert_eq!(shared.pairs, vec![(a, b)]);
        let pair = Slot::Pair {
            index: 0,
            negated: false,
        };
        assert_eq!(shared.lists[&p1], vec![Slot::Item(c), pair]);
        assert_eq!(shared.lists[&p3], vec![Slot::Item(e), Slot::Item(e), pair]);
        assert!(!shared.lists.contains_key(&lonely));
    }

    #[test]
    fn terms_pair_up_with_their_relative_sign() {
        let mut arena = Arena::new();
        let [a, b, c, d] = [0, 1, 2, 3].map(|i| arena.symbol(Symbol::Coordinate(i)));
        // a - b appears as is, negated (-a + b), and not at all in a + b.
        let s1 = arena.linear_combination(&[(a, 1.0), (b, -1.0), (c, 1.0)]);
        let s2 = arena.linear_combination(&[(a, -1.0), (b, 1.0), (d, 1.0)]);
        let s3 = arena.linear_combination(&[(a, 1.0), (b, 1.0), (d, 2.0)]);
        let shared = share_terms(&arena, &[s1, s2, s3]);
        assert_eq!(shared.pairs, vec![(a, b, true)]);
        let pair = |negated| Slot::Pair { index: 0, negated };
        assert_eq!(shared.lists[&s1], vec![Slot::Item((c, false)), pair(false)]);
        assert_eq!(shared.lists[&s2], vec![Slot::Item((d, false)), pair(true)]);
        assert!(!shared.lists.contains_key(&s3));
    }
}
