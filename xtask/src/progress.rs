//! What `cargo xtask gen` says while a long generation runs: a line once the equations are
//! derived, then one per function as it is written (its size and time), so a model that takes
//! minutes shows where it is. A model that generates in a moment prints only its summary.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Duration;

use codegen::{OpCount, Progress};

/// A derivation that takes longer than this, or builds more nodes, starts the progress lines.
const LONG_DERIVATION: Duration = Duration::from_millis(500);
const MANY_NODES: usize = 200_000;

/// Prints progress to stderr for generations that run long.
#[derive(Default)]
pub struct Lines {
    speaking: AtomicBool,
    functions: AtomicUsize,
    written: AtomicUsize,
}

impl Progress for Lines {
    fn derived(&self, model: &str, nodes: usize, functions: usize, time: Duration) {
        let long = time >= LONG_DERIVATION || nodes >= MANY_NODES;
        self.speaking.store(long, Ordering::Relaxed);
        self.functions.store(functions, Ordering::Relaxed);
        self.written.store(0, Ordering::Relaxed);
        if long {
            eprintln!(
                "{model}: derived {nodes} expression nodes in {:.1} s; writing {functions} functions",
                time.as_secs_f64()
            );
        }
    }

    fn function_written(&self, name: &str, ops: OpCount, lines: usize, time: Duration) {
        if !self.speaking.load(Ordering::Relaxed) {
            return;
        }
        let done = self.written.fetch_add(1, Ordering::Relaxed) + 1;
        let total = self.functions.load(Ordering::Relaxed);
        eprintln!(
            "  [{done:>2}/{total}] {name}: {} ops, {lines} lines, {:.2} s",
            ops.arithmetic(),
            time.as_secs_f64()
        );
    }
}
