//! The evaluation plan of one function and the Rust expressions of its nodes.

use std::collections::{HashMap, HashSet};

use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};

use super::{Context, OpCount, index, signed_literal};
use crate::diff::reachable_from;
use crate::expr::{Arena, Id, Node, Symbol};

/// The evaluation plan of one function: which nodes get temporaries, in which order.
pub(super) struct Schedule {
    pub(super) temporaries: HashMap<Id, proc_macro2::Ident>,
    pub(super) statements: Vec<TokenStream>,
    /// Statements that need the accelerations, when those are computed inside the function
    /// (after `statements`) rather than passed in.
    pub(super) deferred: Vec<TokenStream>,
    pub(super) symbols: Vec<Symbol>,
    /// Whether the accelerations are computed in the function, so bound late.
    defer_accelerations: bool,
    pub(super) ops: OpCount,
}

impl Schedule {
    /// The plan for `roots`, with the accelerations read from the input `qdd`.
    pub(super) fn new(ctx: &Context, roots: Vec<Id>) -> Schedule {
        Schedule::plan(ctx, roots, false)
    }

    /// The plan for `roots` in two stages: what does not need the accelerations first, then,
    /// once the function has computed them into `qdd`, the rest.
    pub(super) fn staged(ctx: &Context, roots: Vec<Id>) -> Schedule {
        Schedule::plan(ctx, roots, true)
    }

    fn plan(ctx: &Context, roots: Vec<Id>, defer_accelerations: bool) -> Schedule {
        let arena = ctx.arena;
        let reachable = reachable_from(arena, &roots);
        let mut uses: HashMap<Id, usize> = HashMap::new();
        let mut powered: HashSet<Id> = HashSet::new();
        for &id in &reachable {
            for op in arena.operands(id) {
                *uses.entry(op).or_default() += 1;
            }
            if let Node::Product { factors, .. } = arena.node(id) {
                powered.extend(
                    factors
                        .iter()
                        .filter(|(_, e)| e.abs() >= 2)
                        .map(|&(b, _)| b),
                );
            }
        }
        for &r in &roots {
            *uses.entry(r).or_default() += 1;
        }
        let mut schedule = Schedule {
            temporaries: HashMap::new(),
            statements: Vec::new(),
            deferred: Vec::new(),
            symbols: Vec::new(),
            defer_accelerations,
            ops: OpCount::default(),
        };
        let mut taken: HashSet<String> = HashSet::new();
        let mut counter = 0;
        // Nodes that need an acceleration; operands come before their users in id order.
        let mut late: HashSet<Id> = HashSet::new();
        for &id in &reachable {
            let node = arena.node(id);
            let needs_acceleration = matches!(node, Node::Symbol(Symbol::Acceleration(_)))
                || arena.operands(id).iter().any(|op| late.contains(op));
            if needs_acceleration {
                late.insert(id);
            }
            if let Node::Symbol(s) = node {
                schedule.symbols.push(*s);
                continue;
            }
            if matches!(node, Node::Const(_)) {
                continue;
            }
            schedule.ops = add_ops(schedule.ops, count(arena, id));
            let needs_temp = uses.get(&id).copied().unwrap_or(0) >= 2
                || powered.contains(&id)
                || matches!(node, Node::Sin(_) | Node::Cos(_));
            if !needs_temp {
                continue;
            }
            let name = temporary_name(ctx, id, &mut taken, &mut counter);
            let ident = format_ident!("{name}");
            let value = schedule.inline(ctx, id);
            let statement = quote!(let #ident = #value;);
            if defer_accelerations && needs_acceleration {
                schedule.deferred.push(statement);
            } else {
                schedule.statements.push(statement);
            }
            schedule.temporaries.insert(id, ident);
        }
        schedule.symbols.sort();
        schedule.symbols.dedup();
        schedule
    }

    /// `let` bindings that give every input element the function reads a readable name.
    pub(super) fn bindings(&self, ctx: &Context) -> Vec<TokenStream> {
        self.bind(ctx, |s| {
            !(self.defer_accelerations && matches!(s, Symbol::Acceleration(_)))
        })
    }

    /// The bindings of the accelerations from `qdd`, for a staged plan once `qdd` is written.
    pub(super) fn deferred_bindings(&self, ctx: &Context) -> Vec<TokenStream> {
        self.bind(ctx, |s| matches!(s, Symbol::Acceleration(_)))
    }

    fn bind(&self, ctx: &Context, wanted: impl Fn(Symbol) -> bool) -> Vec<TokenStream> {
        self.symbols
            .iter()
            .filter(|&&s| wanted(s))
            .filter_map(|&s| {
                let name = format_ident!("{}", ctx.symbol_name(s));
                let source = match s {
                    Symbol::Coordinate(i) => {
                        let i = index(i);
                        quote!(q[#i])
                    }
                    Symbol::Speed(i) => {
                        let i = index(i);
                        quote!(qd[#i])
                    }
                    Symbol::Road(i) => {
                        let i = index(i);
                        quote!(road[#i])
                    }
                    Symbol::RoadRate(i) => {
                        let i = index(i);
                        quote!(road_rate[#i])
                    }
                    Symbol::Acceleration(i) => {
                        let i = index(i);
                        quote!(qdd[#i])
                    }
                    Symbol::Force(i) => {
                        let i = index(i);
                        quote!(tau[#i])
                    }
                    Symbol::Param(_) => return None,
                };
                Some(quote!(let #name = #source;))
            })
            .collect()
    }

    /// The expression for `id` where it is used: its temporary, its symbol, or the node inline.
    pub(super) fn expr(&self, ctx: &Context, id: Id) -> TokenStream {
        if let Some(ident) = self.temporaries.get(&id) {
            return quote!(#ident);
        }
        match ctx.arena.node(id) {
            Node::Const(b) => signed_literal(Arena::number(*b)),
            Node::Symbol(_) => symbol_tokens(ctx, id),
            _ => self.inline(ctx, id),
        }
    }

    /// The expression as an operand of `*` or `/`: sums get parentheses.
    fn factor(&self, ctx: &Context, id: Id) -> TokenStream {
        let e = self.expr(ctx, id);
        let is_inline_sum =
            !self.temporaries.contains_key(&id) && matches!(ctx.arena.node(id), Node::Sum { .. });
        let is_negative_constant = ctx.arena.as_constant(id).is_some_and(|x| x < 0.0);
        if is_inline_sum || is_negative_constant {
            quote!((#e))
        } else {
            e
        }
    }

    /// The node itself, written out once.
    fn inline(&self, ctx: &Context, id: Id) -> TokenStream {
        match ctx.arena.node(id) {
            Node::Const(_) | Node::Symbol(_) => self.expr(ctx, id),
            Node::Sin(a) => {
                let a = self.expr(ctx, *a);
                quote!(sin(#a))
            }
            Node::Cos(a) => {
                let a = self.expr(ctx, *a);
                quote!(cos(#a))
            }
            Node::Sum { constant, terms } => {
                let mut out = TokenStream::new();
                for (k, &(t, c)) in terms.iter().enumerate() {
                    let c = Arena::number(c);
                    let magnitude = c.abs();
                    let term = if magnitude == 1.0 {
                        self.factor(ctx, t)
                    } else {
                        let lit = Literal::f64_unsuffixed(magnitude);
                        let f = self.factor(ctx, t);
                        quote!(#lit * #f)
                    };
                    out.extend(match (k == 0, c < 0.0) {
                        (true, false) => term,
                        (true, true) => quote!(-#term),
                        (false, false) => quote!(+ #term),
                        (false, true) => quote!(- #term),
                    });
                }
                let constant = Arena::number(*constant);
                if constant != 0.0 {
                    let lit = Literal::f64_unsuffixed(constant.abs());
                    out.extend(if constant < 0.0 {
                        quote!(- #lit)
                    } else {
                        quote!(+ #lit)
                    });
                }
                out
            }
            Node::Product {
                coefficient,
                factors,
            } => {
                let coefficient = Arena::number(*coefficient);
                let mut numerator: Vec<TokenStream> = Vec::new();
                if coefficient.abs() != 1.0 {
                    let lit = Literal::f64_unsuffixed(coefficient.abs());
                    numerator.push(quote!(#lit));
                }
                let mut denominator: Vec<TokenStream> = Vec::new();
                for &(base, e) in factors {
                    let f = self.factor(ctx, base);
                    let target = if e > 0 {
                        &mut numerator
                    } else {
                        &mut denominator
                    };
                    for _ in 0..e.unsigned_abs() {
                        target.push(f.clone());
                    }
                }
                let num = join_product(&numerator);
                let sign = if coefficient < 0.0 {
                    quote!(-)
                } else {
                    quote!()
                };
                match denominator.len() {
                    0 => quote!(#sign #num),
                    1 => {
                        let d = &denominator[0];
                        quote!(#sign #num / #d)
                    }
                    _ => {
                        let d = join_product(&denominator);
                        quote!(#sign #num / (#d))
                    }
                }
            }
        }
    }
}

/// `a * b * c`, or `1.0` for no factors.
fn join_product(factors: &[TokenStream]) -> TokenStream {
    if factors.is_empty() {
        return quote!(1.0);
    }
    let first = &factors[0];
    let rest = &factors[1..];
    quote!(#first #(* #rest)*)
}

fn symbol_tokens(ctx: &Context, id: Id) -> TokenStream {
    let Node::Symbol(s) = ctx.arena.node(id) else {
        unreachable!("symbol_tokens on a non-symbol")
    };
    let name = format_ident!("{}", ctx.symbol_name(*s));
    match s {
        Symbol::Param(_) => quote!(p.#name),
        _ => quote!(#name),
    }
}

fn temporary_name(
    ctx: &Context,
    id: Id,
    taken: &mut HashSet<String>,
    counter: &mut usize,
) -> String {
    let arena = ctx.arena;
    let base = match arena.node(id) {
        Node::Sin(a) | Node::Cos(a) if matches!(arena.node(*a), Node::Symbol(_)) => {
            let Node::Symbol(s) = arena.node(*a) else {
                unreachable!()
            };
            let prefix = if matches!(arena.node(id), Node::Sin(_)) {
                "s"
            } else {
                "c"
            };
            Some(format!("{prefix}_{}", ctx.symbol_name(*s)))
        }
        _ => arena.hint_of(id).map(str::to_string),
    };
    let name = match base {
        Some(b) if !taken.contains(&b) => b,
        Some(b) => (2..)
            .map(|k| format!("{b}_{k}"))
            .find(|n| !taken.contains(n))
            .unwrap_or_default(),
        None => loop {
            let n = format!("t{counter}");
            *counter += 1;
            if !taken.contains(&n) {
                break n;
            }
        },
    };
    taken.insert(name.clone());
    name
}

pub(super) fn add_ops(a: OpCount, b: OpCount) -> OpCount {
    OpCount {
        add: a.add + b.add,
        mul: a.mul + b.mul,
        div: a.div + b.div,
        trig: a.trig + b.trig,
    }
}

/// The operations needed to evaluate one node from its operands.
fn count(arena: &Arena, id: Id) -> OpCount {
    match arena.node(id) {
        Node::Const(_) | Node::Symbol(_) => OpCount::default(),
        Node::Sin(_) | Node::Cos(_) => OpCount {
            trig: 1,
            ..OpCount::default()
        },
        Node::Sum { constant, terms } => OpCount {
            add: terms.len() - 1 + usize::from(Arena::number(*constant) != 0.0),
            mul: terms
                .iter()
                .filter(|&&(_, c)| Arena::number(c).abs() != 1.0)
                .count(),
            ..OpCount::default()
        },
        Node::Product {
            coefficient,
            factors,
        } => {
            let up: u32 = factors
                .iter()
                .filter(|f| f.1 > 0)
                .map(|f| f.1.unsigned_abs())
                .sum();
            let down: u32 = factors
                .iter()
                .filter(|f| f.1 < 0)
                .map(|f| f.1.unsigned_abs())
                .sum();
            let scaled = u32::from(Arena::number(*coefficient).abs() != 1.0);
            let numerator_factors = up + scaled;
            OpCount {
                mul: (numerator_factors.saturating_sub(1) + down.saturating_sub(1)) as usize,
                div: usize::from(down > 0),
                ..OpCount::default()
            }
        }
    }
}
