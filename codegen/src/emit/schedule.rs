//! The evaluation plan of one function and the Rust expressions of its nodes.

// FxHash: the keys are small integers and nodes, hashed millions of times per model.
use rustc_hash::{FxHashMap as HashMap, FxHashSet as HashSet};

use super::Context;
use super::pairs::{Factor, SharedPairs};
use super::text::{float, signed_float};
use crate::diff::reachable_from;
use crate::expr::{Arena, Id, Node, Symbol};

/// The evaluation plan of one function: which nodes get temporaries, in which order.
pub(super) struct Schedule {
    pub(super) temporaries: HashMap<Id, String>,
    pub(super) statements: Vec<String>,
    /// Statements that need the accelerations, when those are computed inside the function
    /// (after `statements`) rather than passed in.
    pub(super) deferred: Vec<String>,
    pub(super) symbols: Vec<Symbol>,
    /// Whether the accelerations are computed in the function, so bound late.
    defer_accelerations: bool,
    /// `k · Π f` written as `k * u` where the plan also computes `u = Π f` (earlier): one
    /// multiplication instead of one per factor. Maps the scaled node to `u`.
    scaled: HashMap<Id, Id>,
    /// `-S` written as the negation of `S` where the plan computes `S` (earlier). Maps the
    /// negated sum to `S`.
    negated: HashMap<Id, Id>,
    /// Pairs of factors shared by several products, each computed once.
    pairs: SharedPairs,
    /// The temporary of each shared pair.
    pair_names: Vec<String>,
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
        let mut in_plan = vec![false; arena.len()];
        for &id in &reachable {
            in_plan[id.index()] = true;
        }
        let mut scaled: HashMap<Id, Id> = HashMap::default();
        for &id in &reachable {
            if let Some(unit) = unit_product(arena, id).filter(|u| in_plan[u.index()] && *u < id) {
                scaled.insert(id, unit);
            }
        }
        let mut negated: HashMap<Id, Id> = HashMap::default();
        for &id in &reachable {
            if let Some(base) = negation(arena, id).filter(|b| in_plan[b.index()] && *b < id) {
                negated.insert(id, base);
            }
        }
        let products: Vec<Id> = reachable
            .iter()
            .copied()
            .filter(|id| {
                matches!(arena.node(*id), Node::Product { .. }) && !scaled.contains_key(id)
            })
            .collect();
        let pairs = super::pairs::share(arena, &products);
        // Per node, by index: how often it is used as written, and whether it is written as a
        // factor more than once in one product (so it needs a name).
        let mut uses = vec![0usize; arena.len()];
        let mut powered = vec![false; arena.len()];
        let mut count_distinct = |list: &mut Vec<Id>| {
            list.sort();
            for w in list.windows(2) {
                if w[0] == w[1] {
                    powered[w[0].index()] = true;
                }
            }
            list.dedup();
            for x in list.iter() {
                uses[x.index()] += 1;
            }
        };
        for &id in &reachable {
            let mut operands: Vec<Id> = if let Some(&unit) = scaled.get(&id) {
                vec![unit]
            } else if let Some(&base) = negated.get(&id) {
                vec![base]
            } else if let Some(list) = pairs.factors.get(&id) {
                let mut written: Vec<Id> = list
                    .iter()
                    .filter_map(|f| match f {
                        Factor::Node(x) => Some(*x),
                        Factor::Pair(_) => None,
                    })
                    .collect();
                if let Node::Product { factors, .. } = arena.node(id) {
                    written.extend(factors.iter().filter(|f| f.1 < 0).map(|f| f.0));
                }
                written
            } else {
                let mut written = Vec::new();
                if let Node::Product { factors, .. } = arena.node(id) {
                    for &(b, e) in factors {
                        written.extend(std::iter::repeat_n(b, e.unsigned_abs() as usize));
                    }
                } else {
                    arena.for_each_operand(id, |op| written.push(op));
                }
                written
            };
            count_distinct(&mut operands);
        }
        for &(a, b) in &pairs.pairs {
            count_distinct(&mut vec![a, b]);
        }
        for &r in &roots {
            uses[r.index()] += 1;
        }
        // Each pair is written right after the later of its two factors.
        let mut pending_pairs: Vec<(Id, usize)> = pairs
            .pairs
            .iter()
            .enumerate()
            .map(|(k, &(_, b))| (b, k))
            .collect();
        pending_pairs.sort();
        let mut next_pair = 0;
        let mut schedule = Schedule {
            temporaries: HashMap::default(),
            statements: Vec::new(),
            deferred: Vec::new(),
            symbols: Vec::new(),
            defer_accelerations,
            scaled,
            negated,
            pair_names: vec![String::new(); pairs.pairs.len()],
            pairs,
        };
        let mut taken: HashSet<String> = HashSet::default();
        let mut counter = 0;
        // Nodes that need an acceleration; operands come before their users in id order.
        let mut late = vec![false; arena.len()];
        let mut late_pairs = vec![false; schedule.pairs.pairs.len()];
        for &id in reachable
            .iter()
            .chain(std::iter::once(&Id::from_index(arena.len())))
        {
            while next_pair < pending_pairs.len() && pending_pairs[next_pair].0 < id {
                let k = pending_pairs[next_pair].1;
                next_pair += 1;
                let (a, b) = schedule.pairs.pairs[k];
                let name = temporary_name(ctx, None, &mut taken, &mut counter);
                let mut value = String::new();
                schedule.write_factor(ctx, a, &mut value);
                value.push_str(" * ");
                schedule.write_factor(ctx, b, &mut value);
                let statement = format!("let {name} = {value};");
                late_pairs[k] = late[a.index()] || late[b.index()];
                if defer_accelerations && late_pairs[k] {
                    schedule.deferred.push(statement);
                } else {
                    schedule.statements.push(statement);
                }
                schedule.pair_names[k] = name;
            }
            if id.index() == arena.len() {
                break;
            }
            let node = arena.node(id);
            let mut needs_acceleration = matches!(node, Node::Symbol(Symbol::Acceleration(_)));
            if let Some(list) = schedule.pairs.factors.get(&id) {
                for f in list {
                    if let Factor::Pair(k) = f {
                        needs_acceleration |= late_pairs[*k];
                    }
                }
            }
            arena.for_each_operand(id, |op| needs_acceleration |= late[op.index()]);
            late[id.index()] = needs_acceleration;
            if let Node::Symbol(s) = node {
                schedule.symbols.push(*s);
                continue;
            }
            if matches!(node, Node::Const(_)) {
                continue;
            }
            let needs_temp = uses[id.index()] >= 2
                || powered[id.index()]
                || matches!(node, Node::Sin(_) | Node::Cos(_));
            if !needs_temp {
                continue;
            }
            if schedule.temporaries.contains_key(&id) {
                continue; // the second of a sine-cosine pair
            }
            let name = temporary_name(ctx, Some(id), &mut taken, &mut counter);
            let statement = match partner(arena, id).filter(|p| in_plan[p.index()]) {
                // sin and cos of one angle from one call, which shares the range reduction.
                Some(other) => {
                    let other_name = temporary_name(ctx, Some(other), &mut taken, &mut counter);
                    let angle = schedule.expr(ctx, arena.operands(id)[0]);
                    let statement = if matches!(node, Node::Sin(_)) {
                        format!("let ({name}, {other_name}) = sincos({angle});")
                    } else {
                        format!("let ({other_name}, {name}) = sincos({angle});")
                    };
                    schedule.temporaries.insert(other, other_name);
                    statement
                }
                None => format!("let {name} = {};", schedule.inline(ctx, id)),
            };
            if defer_accelerations && needs_acceleration {
                schedule.deferred.push(statement);
            } else {
                schedule.statements.push(statement);
            }
            schedule.temporaries.insert(id, name);
        }
        schedule.symbols.sort();
        schedule.symbols.dedup();
        schedule
    }

    /// `let` bindings that give every input element the function reads a readable name.
    pub(super) fn bindings(&self, ctx: &Context) -> Vec<String> {
        self.bind(ctx, |s| {
            !(self.defer_accelerations && matches!(s, Symbol::Acceleration(_)))
        })
    }

    /// The bindings of the accelerations from `qdd`, for a staged plan once `qdd` is written.
    pub(super) fn deferred_bindings(&self, ctx: &Context) -> Vec<String> {
        self.bind(ctx, |s| matches!(s, Symbol::Acceleration(_)))
    }

    fn bind(&self, ctx: &Context, wanted: impl Fn(Symbol) -> bool) -> Vec<String> {
        self.symbols
            .iter()
            .filter(|&&s| wanted(s))
            .filter_map(|&s| {
                let source = match s {
                    Symbol::Coordinate(i) => format!("q[{i}]"),
                    Symbol::Speed(i) => format!("qd[{i}]"),
                    Symbol::Road(i) => format!("road[{i}]"),
                    Symbol::RoadRate(i) => format!("road_rate[{i}]"),
                    Symbol::Acceleration(i) => format!("qdd[{i}]"),
                    Symbol::Force(i) => format!("tau[{i}]"),
                    Symbol::Param(_) => return None,
                };
                Some(format!("let {} = {source};", ctx.symbol_name(s)))
            })
            .collect()
    }

    /// The expression for `id` where it is used: its temporary, its symbol, or the node inline.
    pub(super) fn expr(&self, ctx: &Context, id: Id) -> String {
        let mut out = String::new();
        self.write_expr(ctx, id, &mut out);
        out
    }

    fn write_expr(&self, ctx: &Context, id: Id, out: &mut String) {
        if let Some(name) = self.temporaries.get(&id) {
            out.push_str(name);
            return;
        }
        match ctx.arena.node(id) {
            Node::Const(b) => out.push_str(&signed_float(Arena::number(*b))),
            Node::Symbol(s) => {
                if matches!(s, Symbol::Param(_)) {
                    out.push_str("p.");
                }
                out.push_str(&ctx.symbol_name(*s));
            }
            _ => self.write_inline(ctx, id, out),
        }
    }

    /// The expression as an operand of `*` or `/`: sums get parentheses.
    fn write_factor(&self, ctx: &Context, id: Id, out: &mut String) {
        let is_inline_sum =
            !self.temporaries.contains_key(&id) && matches!(ctx.arena.node(id), Node::Sum { .. });
        let is_negative_constant = ctx.arena.as_constant(id).is_some_and(|x| x < 0.0);
        if is_inline_sum || is_negative_constant {
            out.push('(');
            self.write_expr(ctx, id, out);
            out.push(')');
        } else {
            self.write_expr(ctx, id, out);
        }
    }

    /// The node itself, written out once.
    fn inline(&self, ctx: &Context, id: Id) -> String {
        let mut out = String::new();
        self.write_inline(ctx, id, &mut out);
        out
    }

    /// The terms of a sum whose group has the sign `sign`. A term that is a sum written inline
    /// with coefficient ±1 keeps its parentheses (the shape of the sum, which is what lets the
    /// additions run in parallel) but gives its constant to `constant`, so every constant of the
    /// group is added once, at the end.
    fn write_terms(
        &self,
        ctx: &Context,
        terms: &[(Id, u64)],
        sign: f64,
        constant: &mut f64,
        out: &mut String,
    ) {
        for (k, &(t, c)) in terms.iter().enumerate() {
            let mut c = Arena::number(c);
            let mut t = t;
            if let Some(&base) = self
                .negated
                .get(&t)
                .filter(|_| !self.temporaries.contains_key(&t))
            {
                (t, c) = (base, -c);
            }
            out.push_str(match (k == 0, c < 0.0) {
                (true, false) => "",
                (true, true) => "-",
                (false, false) => " + ",
                (false, true) => " - ",
            });
            if c.abs() != 1.0 {
                out.push_str(&float(c.abs()));
                out.push_str(" * ");
                self.write_factor(ctx, t, out);
                continue;
            }
            match ctx.arena.node(t) {
                Node::Sum {
                    constant: inner,
                    terms: inner_terms,
                } if !self.temporaries.contains_key(&t)
                    && inner_terms.len() >= 2
                    && Arena::number(*inner) != 0.0 =>
                {
                    *constant += sign * c * Arena::number(*inner);
                    out.push('(');
                    self.write_terms(ctx, inner_terms, sign * c, constant, out);
                    out.push(')');
                }
                _ => self.write_factor(ctx, t, out),
            }
        }
    }

    fn write_inline(&self, ctx: &Context, id: Id, out: &mut String) {
        match ctx.arena.node(id) {
            Node::Const(_) | Node::Symbol(_) => self.write_expr(ctx, id, out),
            Node::Sin(a) | Node::Cos(a) => {
                let name = if matches!(ctx.arena.node(id), Node::Sin(_)) {
                    "sin("
                } else {
                    "cos("
                };
                out.push_str(name);
                self.write_expr(ctx, *a, out);
                out.push(')');
            }
            Node::Sum { .. } if self.negated.contains_key(&id) => {
                out.push('-');
                self.write_factor(ctx, self.negated[&id], out);
            }
            Node::Sum { constant, terms } => {
                let mut constant = Arena::number(*constant);
                self.write_terms(ctx, terms, 1.0, &mut constant, out);
                if constant != 0.0 {
                    out.push_str(if constant < 0.0 { " - " } else { " + " });
                    out.push_str(&float(constant.abs()));
                }
            }
            Node::Product { coefficient, .. } if self.scaled.contains_key(&id) => {
                let coefficient = Arena::number(*coefficient);
                out.push_str(&signed_float(coefficient));
                out.push_str(" * ");
                self.write_factor(ctx, self.scaled[&id], out);
            }
            Node::Product {
                coefficient,
                factors,
            } => {
                let coefficient = Arena::number(*coefficient);
                if coefficient < 0.0 {
                    out.push('-');
                }
                let mut first = true;
                let mut separator = |out: &mut String| {
                    if !std::mem::take(&mut first) {
                        out.push_str(" * ");
                    }
                };
                if coefficient.abs() != 1.0 {
                    separator(out);
                    out.push_str(&float(coefficient.abs()));
                }
                if let Some(list) = self.pairs.factors.get(&id) {
                    for f in list {
                        separator(out);
                        match f {
                            Factor::Node(base) => self.write_factor(ctx, *base, out),
                            Factor::Pair(k) => out.push_str(&self.pair_names[*k]),
                        }
                    }
                } else {
                    for &(base, e) in factors.iter().filter(|f| f.1 > 0) {
                        for _ in 0..e {
                            separator(out);
                            self.write_factor(ctx, base, out);
                        }
                    }
                }
                if first {
                    out.push_str("1.0");
                }
                let denominator: Vec<(Id, i32)> =
                    factors.iter().filter(|f| f.1 < 0).copied().collect();
                let count: u32 = denominator.iter().map(|f| f.1.unsigned_abs()).sum();
                if count == 0 {
                    return;
                }
                out.push_str(" / ");
                if count > 1 {
                    out.push('(');
                }
                let mut first = true;
                for (base, e) in denominator {
                    for _ in 0..e.unsigned_abs() {
                        if !std::mem::take(&mut first) {
                            out.push_str(" * ");
                        }
                        self.write_factor(ctx, base, out);
                    }
                }
                if count > 1 {
                    out.push(')');
                }
            }
        }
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

/// `cos(a)` for `sin(a)` and the other way round, when the arena has it.
fn partner(arena: &Arena, id: Id) -> Option<Id> {
    match arena.node(id) {
        Node::Sin(a) => arena.find(&Node::Cos(*a)),
        Node::Cos(a) => arena.find(&Node::Sin(*a)),
        _ => None,
    }
}

/// The name of a node's temporary (`None`: a shared pair): from its hint or its angle where it
/// has one, else the next `t<k>`.
fn temporary_name(
    ctx: &Context,
    id: Option<Id>,
    taken: &mut HashSet<String>,
    counter: &mut usize,
) -> String {
    let arena = ctx.arena;
    let base = match id.map(|id| (id, arena.node(id))) {
        None => None,
        Some((id, node)) => match node {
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
        },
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
