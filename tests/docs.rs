//! docs/fluid.md and docs/canopy.md collect the module documentation of their crates (issue
//! 14: they were copies by hand, with nothing keeping them in sync). Between their markers
//! they are generated from the sources' `//!` docs; this test regenerates them and fails if
//! the committed files differ. `PARADYN_REGEN=1 cargo test --test docs` (or `cargo xtask
//! regen`) writes them; edit the module docs, not the generated part.

use std::path::{Path, PathBuf};

const BEGIN: &str = "<!-- generated from the module docs by `PARADYN_REGEN=1 cargo test --test docs`: edit the sources' //! docs, not this part -->";
const END: &str = "<!-- end of the generated part -->";

/// The `.rs` files of `dir`, recursively, in reading order: a folder's `lib.rs` or `mod.rs`
/// first, then its files and subfolders by name.
fn module_files(dir: &Path) -> Vec<PathBuf> {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort_by_key(|p| {
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        let first = name == "lib.rs" || name == "mod.rs";
        // A folder sorts with the file of its name (`fem/` after `fem.rs`'s place).
        (!first, name.trim_end_matches(".rs").to_string(), p.is_dir())
    });
    let mut out = Vec::new();
    for p in entries {
        if p.is_dir() {
            out.extend(module_files(&p));
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
    out
}

/// The `//!` documentation of a source file: its leading inner doc comment, with its
/// headings moved under the file's `##` heading.
fn module_doc(text: &str) -> Option<String> {
    let mut lines = Vec::new();
    for l in text.lines() {
        let t = l.trim_start();
        if let Some(rest) = t.strip_prefix("//!") {
            let rest = rest.strip_prefix(' ').unwrap_or(rest);
            lines.push(match rest.strip_prefix('#') {
                Some(h) if h.starts_with(' ') || h.starts_with('#') => format!("###{h}"),
                _ => rest.to_string(),
            });
        } else if t.is_empty() || t.starts_with("#![") {
            if !lines.is_empty() {
                lines.push(String::new());
            }
        } else {
            break;
        }
    }
    while lines.last().is_some_and(|l| l.is_empty()) {
        lines.pop();
    }
    (!lines.is_empty()).then(|| lines.join("\n"))
}

/// The generated part for the crate at `crate_dir`.
fn generated(root: &Path, crate_dir: &str) -> String {
    let src = root.join(crate_dir).join("src");
    let mut out = String::new();
    for f in module_files(&src) {
        let text = std::fs::read_to_string(&f).unwrap();
        if let Some(doc) = module_doc(&text) {
            let rel = f
                .strip_prefix(root)
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/");
            out.push_str(&format!("## `{rel}`\n\n{doc}\n\n"));
        }
    }
    out
}

#[test]
fn fluid_and_canopy_docs_are_their_module_docs() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let regen = std::env::var_os("PARADYN_REGEN").is_some();
    let mut stale = Vec::new();
    for (doc, crate_dir) in [
        ("docs/fluid.md", "crates/fluid"),
        ("docs/canopy.md", "crates/canopy"),
    ] {
        let path = root.join(doc);
        let text = std::fs::read_to_string(&path).unwrap();
        let (Some(b), Some(e)) = (text.find(BEGIN), text.find(END)) else {
            panic!("{doc} lacks the generated part's markers");
        };
        let want = format!(
            "{}{BEGIN}\n\n{}{}",
            &text[..b],
            generated(root, crate_dir),
            &text[e..]
        );
        if want != text {
            if regen {
                std::fs::write(&path, &want).unwrap();
            } else {
                stale.push(doc);
            }
        }
    }
    assert!(
        stale.is_empty(),
        "{stale:?} differ from the module docs: run `PARADYN_REGEN=1 cargo test --test docs`"
    );
}

/// The generator keeps a module's doc and its headings, and stops at the first item.
#[test]
fn module_doc_takes_the_leading_inner_doc() {
    let src =
        "//! Title line.\n//!\n//! # Section\n//! Text.\n\n#![allow(x)]\n\nuse a;\n//! not this\n";
    assert_eq!(
        module_doc(src).unwrap(),
        "Title line.\n\n### Section\nText."
    );
    assert_eq!(module_doc("use a;\n"), None);
}
