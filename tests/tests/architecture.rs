//! `docs/architecture.md` shows the crate graph as `cargo metadata` gives
//! it: the block between the markers is generated, and this test fails when
//! it differs. Regenerate it with
//!
//! ```sh
//! TASKFRAME_BLESS=1 cargo test -p taskframe-tests --test e2e architecture
//! ```

use taskframe_tests::workspace::Workspace;

const BEGIN: &str = "<!-- crate-graph:begin (generated: TASKFRAME_BLESS=1 cargo test -p taskframe-tests --test e2e architecture) -->\n";
const END: &str = "<!-- crate-graph:end -->";

/// `doc` with the text between the markers replaced by `graph`.
fn with_graph(doc: &str, graph: &str) -> Option<String> {
    let b = doc.find(BEGIN)? + BEGIN.len();
    let e = b + doc[b..].find(END)?;
    Some(format!("{}{graph}{}", &doc[..b], &doc[e..]))
}

#[test]
fn the_crate_graph_in_the_architecture_doc_is_current() {
    let path = taskframe_tests::root().join("docs/architecture.md");
    let doc = std::fs::read_to_string(&path)
        .unwrap()
        .replace("\r\n", "\n");
    let graph = Workspace::load().render_graph();
    let want = with_graph(&doc, &graph).unwrap_or_else(|| {
        panic!(
            "{}: the markers `{}` and `{END}` are missing",
            path.display(),
            BEGIN.trim_end()
        )
    });
    if want == doc {
        return;
    }
    if std::env::var_os("TASKFRAME_BLESS").is_some_and(|v| v == "1") {
        std::fs::write(&path, want).unwrap();
        return;
    }
    panic!(
        "the crate graph in docs/architecture.md is out of date; regenerate it with\n  TASKFRAME_BLESS=1 cargo test -p taskframe-tests --test e2e architecture\nexpected:\n{graph}"
    );
}

#[test]
fn the_graph_has_every_member_and_its_edges() {
    let ws = Workspace::load();
    let g = ws.render_graph();
    for p in &ws.packages {
        assert!(
            g.contains(&format!("- `{}` (", p.name)),
            "{} missing",
            p.name
        );
    }
    assert!(
        g.contains("  taskframe_plugins --> taskframe_friction\n"),
        "{g}"
    );
    assert!(g.contains("  taskframe --> taskframe_plugins\n"), "{g}");
    assert!(g.contains("taskframe_friction[\"taskframe-friction<br/><small>classifiers/friction/</small>\"]:::plugin"));
    // Dev-dependencies are not edges: the tests crate links everything
    // only as dev-dependencies.
    assert!(!g.contains("taskframe_tests -->"), "{g}");
}

#[test]
fn the_block_is_replaced_between_the_markers_only() {
    let doc = format!("a\n{BEGIN}old\n{END}\nb\n");
    assert_eq!(
        with_graph(&doc, "new\n").unwrap(),
        format!("a\n{BEGIN}new\n{END}\nb\n")
    );
    assert_eq!(with_graph("no markers", "x"), None);
}
