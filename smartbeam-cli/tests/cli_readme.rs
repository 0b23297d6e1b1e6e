//! The README's command table names every option of every subcommand: each long option
//! `smartbeam CMD --help` lists appears in the table rows of `smartbeam CMD`.

use crate::common;
use common::smartbeam;

/// The subcommands (as `smartbeam --help` lists them, without `help`).
fn subcommands(root: &std::path::Path) -> Vec<String> {
    let o = smartbeam(&["--help"], root);
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    text.lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .map(str::to_string)
        .collect()
}

/// The long options `smartbeam CMD --help` lists, without `--help`.
fn long_options(cmd: &str, root: &std::path::Path) -> Vec<String> {
    let o = smartbeam(&[cmd, "--help"], root);
    assert!(o.status.success(), "{cmd} --help");
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    text.lines()
        .filter_map(|l| {
            let l = l.trim_start();
            let l = l.strip_prefix("-h, ").unwrap_or(l);
            let l = if l.len() > 4 && l.as_bytes()[0] == b'-' && l.as_bytes()[2] == b',' {
                &l[4..]
            } else {
                l
            };
            let opt = l.strip_prefix("--")?.split([' ', '=', '<']).next()?;
            Some(format!("--{opt}"))
        })
        .filter(|o| o != "--help")
        .collect()
}

#[test]
fn the_readme_table_names_every_option() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let cmds = subcommands(&root);
    assert!(cmds.len() >= 10, "{cmds:?}");
    let mut missing = Vec::new();
    for cmd in &cmds {
        let prefix = format!("| `smartbeam {cmd}");
        let rows: Vec<&str> = readme
            .lines()
            .filter(|l| l.starts_with(&prefix))
            .filter(|l| l[prefix.len()..].starts_with([' ', '`']))
            .collect();
        if rows.is_empty() {
            missing.push(format!("{cmd}: no row"));
            continue;
        }
        for opt in long_options(cmd, &root) {
            let named = rows.iter().any(|r| {
                r.match_indices(&opt).any(|(i, _)| {
                    !r[i + opt.len()..].starts_with(|c: char| c.is_alphanumeric() || c == '-')
                })
            });
            if !named {
                missing.push(format!("{cmd} {opt}"));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "not in the README's command table: {missing:?}"
    );
}
