fn main() {
    for (arms, links) in [(1, 2), (1, 3), (2, 3), (2, 6), (4, 6)] {
        let text = lab::family::model_text(arms, links);
        let t = std::time::Instant::now();
        let g = codegen::generate(&text, "family.toml").unwrap_or_else(|e| panic!("{e}"));
        let ops: Vec<String> = g
            .functions
            .iter()
            .map(|f| format!("{}={}", f.name, f.ops.arithmetic()))
            .collect();
        println!(
            "{arms}x{links} N={} {:?} nodes={} {}",
            g.model.dof(),
            t.elapsed(),
            g.nodes,
            ops.join(" ")
        );
    }
}
