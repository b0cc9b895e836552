//! The evaluation plan of one function and the Rust expressions of its nodes.

use std::cell::RefCell;

// FxHash: the keys are small integers and nodes, hashed millions of times per model.
use rustc_hash::FxHashMap as HashMap;

use super::Context;
use super::names::Names;
use super::pairs::Slot;
use super::rewrite::{PairRef, Rewrites};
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
    /// Nodes written otherwise than as themselves, to reuse what the function computes anyway.
    rewrites: Rewrites,
    /// The temporary of each shared pair.
    pair_names: HashMap<PairRef, String>,
    /// The local each input element the function reads is bound to.
    symbol_names: HashMap<Symbol, String>,
    /// Every local name of the function, given out once each (see [`super::names`]).
    names: RefCell<Names>,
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
        let rewrites = Rewrites::find(arena, &reachable);
        let uses = Uses::count(arena, &reachable, &roots, &rewrites);
        // Each shared pair is written right after the later of its two nodes.
        let mut pending_pairs: Vec<(Id, PairRef, Id)> = rewrites
            .all_pairs()
            .into_iter()
            .map(|(pair, a, b)| (a.max(b), pair, a.min(b)))
            .collect();
        pending_pairs.sort();
        let mut planner = Planner::new(ctx, &reachable, uses, defer_accelerations, rewrites);
        planner.name_symbols(&reachable);
        let mut pending = pending_pairs.into_iter().peekable();
        for &id in &reachable {
            while let Some((b, pair, a)) = pending.next_if(|p| p.0 < id) {
                planner.pair(pair, a, b);
            }
            planner.node(id);
        }
        for (b, pair, a) in pending {
            planner.pair(pair, a, b);
        }
        let mut schedule = planner.schedule;
        schedule.symbols.sort();
        schedule.symbols.dedup();
        schedule
    }

    /// `let` bindings that give every input element the function reads a readable name.
    pub(super) fn bindings(&self) -> Vec<String> {
        self.bind(|s| !(self.defer_accelerations && matches!(s, Symbol::Acceleration(_))))
    }

    /// The bindings of the accelerations from `qdd`, for a staged plan once `qdd` is written.
    pub(super) fn deferred_bindings(&self) -> Vec<String> {
        self.bind(|s| matches!(s, Symbol::Acceleration(_)))
    }

    fn bind(&self, wanted: impl Fn(Symbol) -> bool) -> Vec<String> {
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
                Some(format!("let {} = {source};", self.symbol_names[&s]))
            })
            .collect()
    }

    /// A local name for the code written around the schedule (factors, mirrored entries):
    /// `wanted`, or a variant of it that no other local of the function has.
    pub(super) fn fresh_name(&self, wanted: &str) -> String {
        self.names.borrow_mut().fresh(wanted)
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
            Node::Symbol(s) => match self.symbol_names.get(s) {
                Some(local) => out.push_str(local),
                None => {
                    out.push_str("p.");
                    out.push_str(&ctx.symbol_name(*s));
                }
            },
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

    /// The value of a shared pair: `a * b`, `a + b` or `a - b`.
    fn pair_value(&self, ctx: &Context, pair: PairRef) -> String {
        let (a, b, operator) = match pair {
            PairRef::Factor(k) => {
                let (a, b) = self.rewrites.factors.pairs[k];
                (a, b, " * ")
            }
            PairRef::Term(k) => {
                let (a, b, minus) = self.rewrites.terms.pairs[k];
                (a, b, if minus { " - " } else { " + " })
            }
        };
        let mut value = String::new();
        self.write_factor(ctx, a, &mut value);
        value.push_str(operator);
        self.write_factor(ctx, b, &mut value);
        value
    }

    /// The terms of the sum `id` as written: its own, or with the shared pairs it takes.
    fn sum_entries(&self, ctx: &Context, id: Id) -> Vec<(Entry, f64)> {
        let Node::Sum { terms, .. } = ctx.arena.node(id) else {
            return Vec::new();
        };
        let own = terms.iter().map(|&(t, c)| (t, Arena::number(c)));
        let Some(list) = self.rewrites.terms.lists.get(&id) else {
            return own.map(|(t, c)| (Entry::Node(t), c)).collect();
        };
        let mut entries: Vec<(Entry, f64)> = own
            .filter(|(_, c)| c.abs() != 1.0)
            .map(|(t, c)| (Entry::Node(t), c))
            .collect();
        let sign = |minus: bool| if minus { -1.0 } else { 1.0 };
        entries.extend(list.iter().map(|slot| match *slot {
            Slot::Item((t, minus)) => (Entry::Node(t), sign(minus)),
            Slot::Pair { index, negated } => (Entry::Pair(PairRef::Term(index)), sign(negated)),
        }));
        entries
    }

    /// The terms of the sum `id`, whose group has the sign `sign`. A term that is a sum written
    /// inline with coefficient ±1 keeps its parentheses (the shape of the sum, which is what
    /// lets the additions run in parallel) but gives its constant to `constant`, so every
    /// constant of the group is added once, at the end.
    ///
    /// Terms that carry the same factor `k` (`|k| != 1`) are written `k * (a ± b ...)`: one
    /// multiplication for the group instead of one per term.
    fn write_terms(&self, ctx: &Context, id: Id, sign: f64, constant: &mut f64, out: &mut String) {
        let entries: Vec<(Entry, f64)> = self
            .sum_entries(ctx, id)
            .into_iter()
            .map(|(entry, c)| match entry {
                Entry::Node(t) if !self.temporaries.contains_key(&t) => {
                    match self.rewrites.negated.get(&t) {
                        Some(&base) => (Entry::Node(base), -c),
                        None => (entry, c),
                    }
                }
                _ => (entry, c),
            })
            .collect();
        let scales: Vec<Option<(f64, f64, Unit)>> = entries
            .iter()
            .map(|&(e, c)| self.scale(ctx, e, c))
            .collect();
        let shares_scale = |k: f64| scales.iter().flatten().filter(|s| s.0 == k).count() >= 2;
        let mut first = true;
        let mut push_sign = |out: &mut String, negative: bool| {
            out.push_str(match (std::mem::take(&mut first), negative) {
                (true, false) => "",
                (true, true) => "-",
                (false, false) => " + ",
                (false, true) => " - ",
            });
        };
        let mut groups: Vec<(f64, Vec<(f64, Unit)>)> = Vec::new();
        for (&(entry, c), scale) in entries.iter().zip(&scales) {
            if let Some((k, s, unit)) = *scale
                && shares_scale(k)
            {
                match groups.iter_mut().find(|g| g.0 == k) {
                    Some(group) => group.1.push((s, unit)),
                    None => groups.push((k, vec![(s, unit)])),
                }
                continue;
            }
            push_sign(out, c < 0.0);
            self.write_entry(ctx, entry, c, sign, constant, out);
        }
        for (k, units) in groups {
            let lead = units[0].0;
            push_sign(out, lead < 0.0);
            out.push_str(&float(k));
            out.push_str(" * (");
            for (i, &(s, unit)) in units.iter().enumerate() {
                if i > 0 {
                    out.push_str(if s * lead < 0.0 { " - " } else { " + " });
                }
                match unit {
                    Unit::Factor(t) => self.write_factor(ctx, t, out),
                    Unit::Product(t) => self.write_product(ctx, t, false, out),
                }
            }
            out.push(')');
        }
    }

    /// One term after its sign: a shared pair, `|c| * t`, a nested sum (its constant lifted,
    /// see [`Schedule::write_terms`]) or the node.
    fn write_entry(
        &self,
        ctx: &Context,
        entry: Entry,
        c: f64,
        sign: f64,
        constant: &mut f64,
        out: &mut String,
    ) {
        let t = match entry {
            Entry::Pair(pair) => {
                out.push_str(&self.pair_names[&pair]);
                return;
            }
            Entry::Node(t) => t,
        };
        if c.abs() != 1.0 {
            out.push_str(&float(c.abs()));
            out.push_str(" * ");
            self.write_factor(ctx, t, out);
            return;
        }
        match ctx.arena.node(t) {
            Node::Sum {
                constant: inner,
                terms: inner_terms,
            } if !self.temporaries.contains_key(&t)
                && !self.rewrites.negated.contains_key(&t)
                && inner_terms.len() >= 2
                && Arena::number(*inner) != 0.0 =>
            {
                *constant += sign * c * Arena::number(*inner);
                out.push('(');
                self.write_terms(ctx, t, sign * c, constant, out);
                out.push(')');
            }
            _ => self.write_factor(ctx, t, out),
        }
    }

    /// A term as `±k · unit` with `|k| != 1`: `(k, sign, unit)`; `None` for a term with no such
    /// factor.
    fn scale(&self, ctx: &Context, entry: Entry, c: f64) -> Option<(f64, f64, Unit)> {
        let Entry::Node(t) = entry else {
            return None;
        };
        if c.abs() != 1.0 {
            return Some((c.abs(), c.signum(), Unit::Factor(t)));
        }
        if self.temporaries.contains_key(&t) {
            return None;
        }
        let Node::Product { coefficient, .. } = ctx.arena.node(t) else {
            return None;
        };
        let k = Arena::number(*coefficient);
        if k.abs() == 1.0 {
            return None;
        }
        let unit = match self.rewrites.scaled.get(&t) {
            Some(&u) => Unit::Factor(u),
            None => Unit::Product(t),
        };
        Some((k.abs(), c.signum() * k.signum(), unit))
    }

    /// A product, with its numeric coefficient and sign or (`with_coefficient` false) without.
    fn write_product(&self, ctx: &Context, id: Id, with_coefficient: bool, out: &mut String) {
        let Node::Product {
            coefficient,
            factors,
        } = ctx.arena.node(id)
        else {
            return;
        };
        let coefficient = if with_coefficient {
            Arena::number(*coefficient)
        } else {
            1.0
        };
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
        if let Some(list) = self.rewrites.factors.lists.get(&id) {
            for slot in list {
                separator(out);
                match slot {
                    Slot::Item(base) => self.write_factor(ctx, *base, out),
                    Slot::Pair { index, .. } => {
                        out.push_str(&self.pair_names[&PairRef::Factor(*index)]);
                    }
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
        let denominator: Vec<(Id, i32)> = factors.iter().filter(|f| f.1 < 0).copied().collect();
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

    fn write_inline(&self, ctx: &Context, id: Id, out: &mut String) {
        match ctx.arena.node(id) {
            Node::Const(_) | Node::Symbol(_) => self.write_expr(ctx, id, out),
            Node::Sin(a) | Node::Cos(a) | Node::Tanh(a) => {
                let name = match ctx.arena.node(id) {
                    Node::Sin(_) => "sin(",
                    Node::Cos(_) => "cos(",
                    _ => "tanh(",
                };
                out.push_str(name);
                self.write_expr(ctx, *a, out);
                out.push(')');
            }
            Node::Sum { .. } if self.rewrites.negated.contains_key(&id) => {
                out.push('-');
                self.write_factor(ctx, self.rewrites.negated[&id], out);
            }
            Node::Sum { constant, .. } => {
                let mut constant = Arena::number(*constant);
                self.write_terms(ctx, id, 1.0, &mut constant, out);
                if constant != 0.0 {
                    out.push_str(if constant < 0.0 { " - " } else { " + " });
                    out.push_str(&float(constant.abs()));
                }
            }
            Node::Product { coefficient, .. } if self.rewrites.scaled.contains_key(&id) => {
                let coefficient = Arena::number(*coefficient);
                out.push_str(&signed_float(coefficient));
                out.push_str(" * ");
                self.write_factor(ctx, self.rewrites.scaled[&id], out);
            }
            Node::Product { .. } => self.write_product(ctx, id, true, out),
        }
    }
}

/// How often each node is read as written, and whether one node writes it more than once (a
/// square), so it needs a name. Indexed by node.
struct Uses {
    count: Vec<usize>,
    powered: Vec<bool>,
}

impl Uses {
    fn count(arena: &Arena, reachable: &[Id], roots: &[Id], rewrites: &Rewrites) -> Uses {
        let mut uses = Uses {
            count: vec![0; arena.len()],
            powered: vec![false; arena.len()],
        };
        for &id in reachable {
            uses.add(rewrites.written_operands(arena, id));
        }
        for (_, a, b) in rewrites.all_pairs() {
            uses.add(vec![a, b]);
        }
        for &r in roots {
            uses.count[r.index()] += 1;
        }
        uses
    }

    /// One node's operands as it writes them.
    fn add(&mut self, mut operands: Vec<Id>) {
        operands.sort();
        for w in operands.windows(2) {
            if w[0] == w[1] {
                self.powered[w[0].index()] = true;
            }
        }
        operands.dedup();
        for x in operands {
            self.count[x.index()] += 1;
        }
    }
}

/// The plan being built, node by node in id order.
struct Planner<'c, 'a> {
    ctx: &'c Context<'a>,
    schedule: Schedule,
    uses: Uses,
    in_plan: Vec<bool>,
    /// Nodes (and pairs) that need an acceleration; operands come before their users.
    late: Vec<bool>,
    late_pairs: HashMap<PairRef, bool>,
}

impl<'c, 'a> Planner<'c, 'a> {
    fn new(
        ctx: &'c Context<'a>,
        reachable: &[Id],
        uses: Uses,
        defer_accelerations: bool,
        rewrites: Rewrites,
    ) -> Self {
        let mut in_plan = vec![false; ctx.arena.len()];
        for &id in reachable {
            in_plan[id.index()] = true;
        }
        Planner {
            ctx,
            schedule: Schedule {
                temporaries: HashMap::default(),
                statements: Vec::new(),
                deferred: Vec::new(),
                symbols: Vec::new(),
                defer_accelerations,
                rewrites,
                pair_names: HashMap::default(),
                symbol_names: HashMap::default(),
                names: RefCell::new(Names::new()),
            },
            uses,
            in_plan,
            late: vec![false; ctx.arena.len()],
            late_pairs: HashMap::default(),
        }
    }

    /// Binds every input element the plan reads to a local named after it, before any
    /// temporary is named, so that the user's names keep their spelling where they can.
    fn name_symbols(&mut self, reachable: &[Id]) {
        let mut symbols: Vec<Symbol> = reachable
            .iter()
            .filter_map(|&id| match self.ctx.arena.node(id) {
                Node::Symbol(s) if !matches!(s, Symbol::Param(_)) => Some(*s),
                _ => None,
            })
            .collect();
        symbols.sort();
        symbols.dedup();
        let names = self.schedule.names.get_mut();
        for s in symbols {
            let local = names.fresh(&self.ctx.symbol_name(s));
            self.schedule.symbol_names.insert(s, local);
        }
    }

    /// A statement, in the first stage or, when it needs the computed accelerations, the second.
    fn push(&mut self, statement: String, late: bool) {
        if self.schedule.defer_accelerations && late {
            self.schedule.deferred.push(statement);
        } else {
            self.schedule.statements.push(statement);
        }
    }

    /// The temporary of a shared pair of the nodes `a` and `b`.
    fn pair(&mut self, pair: PairRef, a: Id, b: Id) {
        let name = temporary_name(self.ctx, None, self.schedule.names.get_mut());
        let statement = format!("let {name} = {};", self.schedule.pair_value(self.ctx, pair));
        let late = self.late[a.index()] || self.late[b.index()];
        self.late_pairs.insert(pair, late);
        self.push(statement, late);
        self.schedule.pair_names.insert(pair, name);
    }

    /// The node `id`: a symbol to bind, nothing (used once: written where it is used), or a
    /// temporary.
    fn node(&mut self, id: Id) {
        let arena = self.ctx.arena;
        let node = arena.node(id);
        let mut late = matches!(node, Node::Symbol(Symbol::Acceleration(_)));
        for pair in self.schedule.rewrites.pairs_of(id) {
            late |= self.late_pairs[&pair];
        }
        arena.for_each_operand(id, |op| late |= self.late[op.index()]);
        self.late[id.index()] = late;
        if let Node::Symbol(s) = node {
            self.schedule.symbols.push(*s);
            return;
        }
        let needs_temp = self.uses.count[id.index()] >= 2
            || self.uses.powered[id.index()]
            || matches!(node, Node::Sin(_) | Node::Cos(_) | Node::Tanh(_));
        // A constant is written as itself; the second of a sine-cosine pair has its name.
        if matches!(node, Node::Const(_))
            || !needs_temp
            || self.schedule.temporaries.contains_key(&id)
        {
            return;
        }
        let name = temporary_name(self.ctx, Some(id), self.schedule.names.get_mut());
        let statement = match partner(arena, id).filter(|p| self.in_plan[p.index()]) {
            // sin and cos of one angle from one call, which shares the range reduction.
            Some(other) => {
                let other_name =
                    temporary_name(self.ctx, Some(other), self.schedule.names.get_mut());
                let angle = self.schedule.expr(self.ctx, arena.operands(id)[0]);
                let statement = if matches!(node, Node::Sin(_)) {
                    format!("let ({name}, {other_name}) = sincos({angle});")
                } else {
                    format!("let ({other_name}, {name}) = sincos({angle});")
                };
                self.schedule.temporaries.insert(other, other_name);
                statement
            }
            None => format!("let {name} = {};", self.schedule.inline(self.ctx, id)),
        };
        self.push(statement, late);
        self.schedule.temporaries.insert(id, name);
    }
}

/// What a group of terms with a common factor multiplies.
#[derive(Clone, Copy)]
enum Unit {
    /// A node, written as a factor.
    Factor(Id),
    /// A product written without its coefficient.
    Product(Id),
}

/// A term of a sum as written.
#[derive(Clone, Copy)]
enum Entry {
    /// A node.
    Node(Id),
    /// A shared pair of terms.
    Pair(PairRef),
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
/// has one, else the next `t<k>`; never one the function has already.
fn temporary_name(ctx: &Context, id: Option<Id>, names: &mut Names) -> String {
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
    match base {
        Some(b) => names.fresh(&b),
        None => names.temporary(),
    }
}
