//! The canopy's module layering: the solver (`fem`) and the configuration (`geometry`) both
//! depend on `material`, `solver` and `frame`, neither on the other, and `material` on neither.

use std::path::Path;

/// The code lines (not comments) of the `.rs` files under `src/<rel>` (a file or a directory)
/// that name `crate::<module>`.
fn uses(rel: &str, module: &str) -> Vec<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src").join(rel);
    let mut files = vec![];
    if root.is_dir() {
        for e in std::fs::read_dir(&root).unwrap() {
            files.push(e.unwrap().path());
        }
    } else {
        files.push(root.with_extension("rs"));
    }
    let pat = format!("crate::{module}");
    let mut hits = vec![];
    for f in files
        .iter()
        .filter(|f| f.extension().is_some_and(|e| e == "rs"))
    {
        let text = std::fs::read_to_string(f).unwrap();
        for (i, l) in text.lines().enumerate() {
            let code = l.split("//").next().unwrap_or("");
            if code.contains(&pat) {
                hits.push(format!("{}:{}: {}", f.display(), i + 1, l.trim()));
            }
        }
    }
    hits
}

#[test]
fn fem_and_geometry_do_not_depend_on_each_other() {
    let mut bad = vec![];
    bad.extend(uses("fem", "geometry"));
    bad.extend(uses("geometry", "fem"));
    for m in ["fem", "geometry", "mesh", "dgb"] {
        bad.extend(uses("material", m));
        bad.extend(uses("solver", m));
        bad.extend(uses("frame", m));
    }
    assert!(bad.is_empty(), "{bad:#?}");
    // The scan sees an import where there is one: the DGB glue joins the two.
    assert!(!uses("dgb", "fem").is_empty() && !uses("dgb", "geometry").is_empty());
}
