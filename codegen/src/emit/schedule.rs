//! The evaluation plan of one function and the Rust expressions of its nodes.

use std::cell::RefCell;

// FxHash: the keys are small integers and nodes, hashed millions of times per model.
use rustc_hash::FxHashMap as HashMap;

use super::Context;
use super::ir::{Atom, Binding, Expr, Func, Index, Name, Op, Statement};
use super::names::Names;
use super::pairs::Slot;
use super::rewrite::{PairRef, Rewrites};
use crate::diff::reachable_from;
use crate::expr::{Arena, Id, Node, Symbol};

/// The evaluation plan of one function: which nodes get temporaries, in which order.
pub(super) struct Schedule {
    pub(super) temporaries: HashMap<Id, Name>,
    pub(super) statements: Vec<Statement>,
    /// Statements that need the accelerations, when those are computed inside the function
    /// (after `statements`) rather than passed in.
    pub(super) deferred: Vec<Statement>,
    pub(super) symbols: Vec<Symbol>,
    /// Whether the accelerations are computed in the function, so bound late.
    defer_accelerations: bool,
    /// Nodes written otherwise than as themselves, to reuse what the function computes anyway.
    rewrites: Rewrites,
    /// The temporary of each shared pair.
    pair_names: HashMap<PairRef, Name>,
    /// The local each input element the function reads is bound to.
    symbol_names: HashMap<Symbol, Name>,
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
        let rewrites = Rewrites::find(arena, &reachable, &ctx.alternatives);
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
    pub(super) fn bindings(&self) -> Vec<Statement> {
        self.bind(|s| !(self.defer_accelerations && matches!(s, Symbol::Acceleration(_))))
    }

    /// The bindings of the accelerations from `qdd`, for a staged plan once `qdd` is written.
    pub(super) fn deferred_bindings(&self) -> Vec<Statement> {
        self.bind(|s| matches!(s, Symbol::Acceleration(_)))
    }

    fn bind(&self, wanted: impl Fn(Symbol) -> bool) -> Vec<Statement> {
        self.symbols
            .iter()
            .filter(|&&s| wanted(s))
            .filter_map(|&s| {
                let (array, i) = match s {
                    Symbol::Coordinate(i) => ("q", i),
                    Symbol::Speed(i) => ("qd", i),
                    Symbol::Road(i) => ("road", i),
                    Symbol::RoadRate(i) => ("road_rate", i),
                    Symbol::Acceleration(i) => ("qdd", i),
                    Symbol::Force(i) => ("tau", i),
                    Symbol::Param(_) => return None,
                };
                let source = Expr::element(array, vec![Index::At(i)]);
                Some(Statement::bind(&self.symbol_names[&s], source))
            })
            .collect()
    }

    /// A local name for the code written around the schedule (factors, mirrored entries):
    /// `wanted`, or a variant of it that no other local of the function has.
    pub(super) fn fresh_name(&self, wanted: &str) -> Name {
        Name::from(self.names.borrow_mut().fresh(wanted))
    }

    /// The expression for `id` where it is used: its temporary, its symbol, or the node inline.
    pub(super) fn expr(&self, ctx: &Context, id: Id) -> Expr {
        if let Some(name) = self.temporaries.get(&id) {
            return Expr::local(name);
        }
        match ctx.arena.node(id) {
            Node::Const(b) => Expr::number(Arena::number(*b)),
            Node::Symbol(s) => match self.symbol_names.get(s) {
                Some(local) => Expr::local(local),
                None => Expr::Atom(Atom::Param(ctx.param_name(*s))),
            },
            _ => self.inline(ctx, id),
        }
    }

    /// The expression as an operand of `*` or `/`: sums get parentheses.
    fn factor(&self, ctx: &Context, id: Id) -> Expr {
        let is_inline_sum =
            !self.temporaries.contains_key(&id) && matches!(ctx.arena.node(id), Node::Sum { .. });
        let is_negative_constant = ctx.arena.as_constant(id).is_some_and(|x| x < 0.0);
        let e = self.expr(ctx, id);
        if is_inline_sum || is_negative_constant {
            e.paren()
        } else {
            e
        }
    }

    /// The value of a shared pair: `a * b`, `a + b` or `a - b`.
    fn pair_value(&self, ctx: &Context, pair: PairRef) -> Expr {
        let (a, b, op) = match pair {
            PairRef::Factor(k) => {
                let (a, b) = self.rewrites.factors.pairs[k];
                (a, b, Op::Mul)
            }
            PairRef::Term(k) => {
                let (a, b, minus) = self.rewrites.terms.pairs[k];
                (a, b, if minus { Op::Sub } else { Op::Add })
            }
        };
        self.factor(ctx, a).then(op, self.factor(ctx, b))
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
    fn terms(&self, ctx: &Context, id: Id, sign: f64, constant: &mut f64) -> Terms {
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
        let mut sum = Terms::default();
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
            let term = self.entry(ctx, entry, c, sign, constant);
            sum.push(c < 0.0, term);
        }
        for (k, units) in groups {
            let lead = units[0].0;
            let mut inside = Terms::default();
            for (i, &(s, unit)) in units.iter().enumerate() {
                let value = match unit {
                    Unit::Factor(t) => self.factor(ctx, t),
                    Unit::Product(t) => self.product(ctx, t, false),
                };
                inside.push(i > 0 && s * lead < 0.0, value);
            }
            let group = Expr::number(k).then(Op::Mul, inside.value().paren());
            sum.push(lead < 0.0, group);
        }
        sum
    }

    /// One term after its sign: a shared pair, `|c| * t`, a nested sum (its constant lifted,
    /// see [`Schedule::terms`]) or the node.
    fn entry(&self, ctx: &Context, entry: Entry, c: f64, sign: f64, constant: &mut f64) -> Expr {
        let t = match entry {
            Entry::Pair(pair) => return Expr::local(&self.pair_names[&pair]),
            Entry::Node(t) => t,
        };
        if c.abs() != 1.0 {
            return Expr::number(c.abs()).then(Op::Mul, self.factor(ctx, t));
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
                self.terms(ctx, t, sign * c, constant).value().paren()
            }
            _ => self.factor(ctx, t),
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
    fn product(&self, ctx: &Context, id: Id, with_coefficient: bool) -> Expr {
        let Node::Product {
            coefficient,
            factors,
        } = ctx.arena.node(id)
        else {
            unreachable!("a product is written from a product node")
        };
        let coefficient = if with_coefficient {
            Arena::number(*coefficient)
        } else {
            1.0
        };
        let mut numerator: Option<Expr> = None;
        let mut times = |e: Expr| {
            numerator = Some(match numerator.take() {
                None => e,
                Some(n) => n.then(Op::Mul, e),
            });
        };
        if coefficient.abs() != 1.0 {
            times(Expr::number(coefficient.abs()));
        }
        if let Some(list) = self.rewrites.factors.lists.get(&id) {
            for slot in list {
                times(match slot {
                    Slot::Item(base) => self.factor(ctx, *base),
                    Slot::Pair { index, .. } => {
                        Expr::local(&self.pair_names[&PairRef::Factor(*index)])
                    }
                });
            }
        } else {
            for &(base, e) in factors.iter().filter(|f| f.1 > 0) {
                for _ in 0..e {
                    times(self.factor(ctx, base));
                }
            }
        }
        let mut value = numerator.unwrap_or_else(|| Expr::number(1.0));
        if coefficient < 0.0 {
            value = value.minus();
        }
        let denominator: Vec<(Id, i32)> = factors.iter().filter(|f| f.1 < 0).copied().collect();
        let count: u32 = denominator.iter().map(|f| f.1.unsigned_abs()).sum();
        if count == 0 {
            return value;
        }
        let mut below: Option<Expr> = None;
        for (base, e) in denominator {
            for _ in 0..e.unsigned_abs() {
                let f = self.factor(ctx, base);
                below = Some(match below.take() {
                    None => f,
                    Some(b) => b.then(Op::Mul, f),
                });
            }
        }
        let below = below.unwrap_or_else(|| Expr::number(1.0));
        value.then(Op::Div, if count > 1 { below.paren() } else { below })
    }

    /// The node itself, written out once.
    fn inline(&self, ctx: &Context, id: Id) -> Expr {
        match ctx.arena.node(id) {
            Node::Const(_) | Node::Symbol(_) => self.expr(ctx, id),
            Node::Sin(a) | Node::Cos(a) | Node::Tanh(a) => {
                let func = match ctx.arena.node(id) {
                    Node::Sin(_) => Func::Sin,
                    Node::Cos(_) => Func::Cos,
                    _ => Func::Tanh,
                };
                Expr::call(func, vec![self.expr(ctx, *a)])
            }
            Node::Sum { .. } if self.rewrites.negated.contains_key(&id) => {
                self.factor(ctx, self.rewrites.negated[&id]).minus()
            }
            Node::Sum { constant, .. } => {
                let mut constant = Arena::number(*constant);
                let mut sum = self.terms(ctx, id, 1.0, &mut constant);
                if constant != 0.0 {
                    sum.push(constant < 0.0, Expr::number(constant.abs()));
                }
                sum.value()
            }
            Node::Product { coefficient, .. } if self.rewrites.scaled.contains_key(&id) => {
                let coefficient = Expr::number(Arena::number(*coefficient));
                coefficient.then(Op::Mul, self.factor(ctx, self.rewrites.scaled[&id]))
            }
            Node::Product { .. } => self.product(ctx, id, true),
        }
    }
}

/// A sum being written term by term, each with its sign: the first a leading `-` when it is
/// negative, the others added or subtracted.
#[derive(Default)]
struct Terms(Option<Expr>);

impl Terms {
    fn push(&mut self, negative: bool, term: Expr) {
        self.0 = Some(match self.0.take() {
            None if negative => term.minus(),
            None => term,
            Some(sum) => sum.then(if negative { Op::Sub } else { Op::Add }, term),
        });
    }

    /// The sum; a sum of no terms (never written) is zero.
    fn value(self) -> Expr {
        self.0.unwrap_or_else(|| Expr::number(0.0))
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
            self.schedule.symbol_names.insert(s, Name::from(local));
        }
    }

    /// A statement, in the first stage or, when it needs the computed accelerations, the second.
    fn push(&mut self, statement: Statement, late: bool) {
        if self.schedule.defer_accelerations && late {
            self.schedule.deferred.push(statement);
        } else {
            self.schedule.statements.push(statement);
        }
    }

    /// The temporary of a shared pair of the nodes `a` and `b`.
    fn pair(&mut self, pair: PairRef, a: Id, b: Id) {
        let name = temporary_name(self.ctx, None, self.schedule.names.get_mut());
        let statement = Statement::bind(&name, self.schedule.pair_value(self.ctx, pair));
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
                let (sine, cosine) = if matches!(node, Node::Sin(_)) {
                    (&name, &other_name)
                } else {
                    (&other_name, &name)
                };
                let names = vec![Binding::new(sine), Binding::new(cosine)];
                let statement = Statement::Let(names, Expr::call(Func::Sincos, vec![angle]));
                self.schedule.temporaries.insert(other, other_name);
                statement
            }
            None => Statement::bind(&name, self.schedule.inline(self.ctx, id)),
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
fn temporary_name(ctx: &Context, id: Option<Id>, names: &mut Names) -> Name {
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
    Name::from(match base {
        Some(b) => names.fresh(&b),
        None => names.temporary(),
    })
}
