//! Helpers shared by the execution tests: the example recipes, edited.
#![allow(dead_code)]

use taskframe_core::params::RecipeSource;
use taskframe_core::pipeline;
use taskframe_core::Recipe;
use taskframe_exec::{execute, Execution, ExecutionStages};

/// `(path, text)` of `examples/<name>.toml`.
pub fn example(name: &str) -> (String, String) {
    let path = format!("{}/../examples/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    (path, text)
}

/// `key = value` set in `[table]` (replacing the line when the example
/// has one).
pub fn with(text: &str, table: &str, extra: &str) -> String {
    let key = extra.split('=').next().unwrap().trim();
    let head = format!("[{table}]\n");
    let start = text.find(&head).unwrap() + head.len();
    let end = text[start..].find("\n[").map_or(text.len(), |i| start + i);
    if let Some(i) = text[start..end].find(&format!("\n{key} =")) {
        let a = start + i + 1;
        let b = a + text[a..].find('\n').unwrap();
        return format!("{}{extra}{}", &text[..a], &text[b..]);
    }
    text.replacen(&head, &format!("{head}{extra}\n"), 1)
}

/// Analyses and executes the recipe `text` (read as if at `path`).
pub fn run(path: &str, text: String) -> Execution {
    let recipe = Recipe::parse(RecipeSource::new(path, text)).unwrap();
    let analysis = pipeline::analyze(&recipe).unwrap();
    let mut stages = ExecutionStages::build(&recipe).unwrap();
    execute(&analysis, &mut stages, &mut |_| {}).unwrap()
}
