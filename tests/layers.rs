//! The layers of the code, checked: a module uses only modules of a lower layer (see `src/lib.rs`),
//! so dependencies run one way and a change low down never needs a change above it to compile.

use std::collections::BTreeMap;
use std::path::Path;

/// Each top-level module and its layer; a module may use only modules of a strictly lower one.
const LAYERS: &[(&str, u8)] = &[
    ("model", 0),
    ("protocol", 0),
    ("platform", 0),
    ("config", 1),
    ("control", 2),
    ("sim", 3),
    ("tank", 3),
    ("backends", 4),
    ("recording", 4),
    ("study", 4),
    ("vision", 4),
    ("live", 5),
    ("optimize", 5),
    ("tracks", 5),
    ("tui", 6),
    ("identify", 6),
    ("cli", 7),
];

fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The top-level modules named after `crate::` in `text`.
fn crate_uses(text: &str) -> Vec<String> {
    text.match_indices("crate::")
        .map(|(i, m)| {
            text[i + m.len()..]
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect::<String>()
        })
        .filter(|name| !name.is_empty())
        .collect()
}

#[test]
fn every_module_uses_only_lower_layers() {
    let layer: BTreeMap<&str, u8> = LAYERS.iter().copied().collect();
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut modules = vec![];
    for entry in std::fs::read_dir(&src).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            modules.push(path.file_name().unwrap().to_string_lossy().into_owned());
        }
    }
    modules.sort();
    let mut listed: Vec<String> = LAYERS.iter().map(|(m, _)| m.to_string()).collect();
    listed.sort();
    assert_eq!(
        modules, listed,
        "every module of src/ has a layer in this test and lib.rs"
    );
    let mut violations = vec![];
    for module in &modules {
        let mut files = vec![];
        rust_files(&src.join(module), &mut files);
        for file in files {
            let text = std::fs::read_to_string(&file).unwrap();
            for used in crate_uses(&text) {
                if used == *module {
                    continue;
                }
                match layer.get(used.as_str()) {
                    Some(l) if *l < layer[module.as_str()] => {}
                    _ => violations.push(format!(
                        "{} (layer {}) uses crate::{used} (layer {:?})",
                        file.strip_prefix(&src).unwrap().display(),
                        layer[module.as_str()],
                        layer.get(used.as_str())
                    )),
                }
            }
        }
    }
    assert!(violations.is_empty(), "{}", violations.join("\n"));
}

#[test]
fn the_checker_sees_a_use_in_the_wrong_direction() {
    assert_eq!(
        crate_uses("use crate::sim::SwimSettings;\nlet x = crate::model::Fish::prototype();"),
        ["sim", "model"]
    );
}

#[test]
fn commands_never_use_each_other() {
    let cli = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/cli");
    let commands: Vec<String> = std::fs::read_dir(&cli)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with("_cmd.rs") || n.ends_with("_cmds.rs"))
        .map(|n| n.trim_end_matches(".rs").to_string())
        .collect();
    assert!(commands.len() >= 5, "{commands:?}");
    let mut violations = vec![];
    for command in &commands {
        let text = std::fs::read_to_string(cli.join(format!("{command}.rs"))).unwrap();
        for other in commands.iter().filter(|o| *o != command) {
            if text.contains(&format!("super::{other}")) || text.contains(&format!("cli::{other}"))
            {
                violations.push(format!("{command} uses {other}"));
            }
        }
    }
    assert!(violations.is_empty(), "{}", violations.join("\n"));
}

/// The lines (from 1) of `text` that read the environment outside a function under
/// `#[cfg(feature = "test-hooks")]` (the attribute within the few lines above the read).
fn unguarded_env_reads(text: &str) -> Vec<usize> {
    let lines: Vec<&str> = text.lines().collect();
    (0..lines.len())
        .filter(|&i| lines[i].contains("env::var") && !lines[i].trim_start().starts_with("//"))
        .filter(|&i| {
            !lines[i.saturating_sub(6)..i]
                .iter()
                .any(|l| l.contains("#[cfg(feature = \"test-hooks\")]"))
        })
        .map(|i| i + 1)
        .collect()
}

/// The tests' hooks stay out of the operator's binary: the source reads an environment
/// variable only under the `test-hooks` feature, which the README's test command enables.
#[test]
fn the_environment_is_read_only_by_test_hooks_behind_their_feature() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = vec![];
    rust_files(&src, &mut files);
    let violations: Vec<String> = files
        .iter()
        .flat_map(|f| {
            let text = std::fs::read_to_string(f).unwrap();
            unguarded_env_reads(&text)
                .into_iter()
                .map(move |line| format!("{}:{line}", f.display()))
        })
        .collect();
    assert!(violations.is_empty(), "{}", violations.join("\n"));
}

#[test]
fn the_checker_sees_an_environment_read_outside_the_hooks() {
    let planted = "fn speed() -> f64 {\n    std::env::var(\"SPEED\").map_or(1.0, |_| 2.0)\n}\n";
    assert_eq!(unguarded_env_reads(planted), [2]);
    let hook = "#[cfg(feature = \"test-hooks\")]\nfn fault(p: &str) -> bool {\n    \
                std::env::var(\"F\").is_ok_and(|v| v == p)\n}\n";
    assert!(unguarded_env_reads(hook).is_empty());
}
