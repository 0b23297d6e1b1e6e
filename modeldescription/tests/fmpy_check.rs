//! Independent check by fmpy (the project venv's FMI library): our XML must pass the FMI 2.0
//! XSD that fmpy ships and fmpy's own model-description checks (variable names, the
//! causality/variability/initial table, start values, units, ModelStructure), and fmpy's
//! verdict on every causality × variability × initial × start combination must agree with
//! ours.
//!
//! Needs `.venv/` (created by `scripts/env.sh`, which every build of this workspace needs
//! anyway for fmi-sys); the test fails with that instruction if it is missing.

use std::path::{Path, PathBuf};
use std::process::Command;

use modeldescription::*;

use crate::support;

use crate::roundtrip;

fn python() -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../.venv/bin/python");
    assert!(
        p.exists(),
        "{} missing: run `source scripts/env.sh` first",
        p.display()
    );
    p
}

/// Runs fmpy on each file; returns, per file, the problems it reports (empty = accepted).
fn fmpy_problems(files: &[PathBuf]) -> Vec<Vec<String>> {
    // The XSD is compiled once; fmpy's semantic checks run on the parsed description.
    const SCRIPT: &str = r#"
import json, os, sys
import fmpy
from lxml import etree
from fmpy.model_description import read_model_description
from fmpy.validation import validate_model_description
xsd = os.path.join(os.path.dirname(fmpy.__file__), 'schema', 'fmi2', 'fmi2ModelDescription.xsd')
schema = etree.XMLSchema(file=xsd)
for path in sys.argv[1:]:
    problems = []
    if not schema.validate(etree.parse(path)):
        problems += ['XSD: ' + e.message for e in schema.error_log]
    try:
        md = read_model_description(path, validate=False)
        # fmpy builds a Lark parser per call for the name check: only where names vary.
        names = os.path.basename(path).startswith('names')
        problems += validate_model_description(md, validate_variable_names=names,
                                               validate_model_structure=True)
    except Exception as e:
        problems.append(type(e).__name__ + ': ' + str(e))
    print(json.dumps(problems))
"#;
    let out = Command::new(python())
        .arg("-c")
        .arg(SCRIPT)
        .args(files)
        .output()
        .expect("running the venv python");
    assert!(
        out.status.success(),
        "python failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), files.len(), "{text}");
    lines
        .iter()
        .map(|l| {
            // Each line is a JSON list of strings; an empty list is "[]".
            let l = l.trim();
            if l == "[]" {
                Vec::new()
            } else {
                vec![l.to_string()]
            }
        })
        .collect()
}

fn dir() -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("md-fmpy-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn fmpy_accepts_what_we_write_and_agrees_on_every_combination() {
    let d = dir();
    let mut files = Vec::new();
    let mut ours = Vec::new();
    let mut labels = Vec::new();

    let sample = roundtrip::sample();
    let f = d.join("names-sample.xml");
    std::fs::write(&f, sample.to_xml_bytes()).unwrap();
    files.push(f);
    ours.push(true);
    labels.push("sample".to_string());

    for (c, v, initial, with_start, var) in support::variable_cases() {
        let md = support::single(var);
        let label = format!("{c}-{v}-{initial:?}-{with_start}");
        let f = d.join(format!("{label}.xml"));
        std::fs::write(&f, md.to_xml_bytes()).unwrap();
        files.push(f);
        ours.push(md.validate().is_ok());
        labels.push(label);
    }

    // Structured names: one file of names we accept, one of names we reject.
    for (tag, names) in [("good", support::GOOD_NAMES), ("bad", support::BAD_NAMES)] {
        let mut b = ModelDescriptionBuilder::new("N", "N");
        b.add_variable(ScalarVariable::real("placeholder", 0));
        let mut md = b.build().unwrap();
        md.model_variables = names
            .iter()
            .zip(0..)
            .map(|(n, vr)| ScalarVariable::real(*n, vr))
            .collect();
        md.model_structure = ModelStructure::default();
        let f = d.join(format!("names-{tag}.xml"));
        std::fs::write(&f, md.to_xml_bytes()).unwrap();
        files.push(f);
        ours.push(md.validate().is_ok());
        labels.push(format!("names-{tag}"));
        for n in names {
            let ok = modeldescription::validate::check_structured_name(n).is_ok();
            assert_eq!(ok, tag == "good", "{n}");
        }
    }

    let theirs = fmpy_problems(&files);
    assert!(
        theirs[0].is_empty(),
        "fmpy rejects our sample: {:?}",
        theirs[0]
    );
    let mut disagreements = Vec::new();
    let n = files.len();
    assert!(
        theirs[n - 2].is_empty(),
        "fmpy rejects good names: {:?}",
        theirs[n - 2]
    );
    for name in support::BAD_NAMES {
        let quoted = format!("\\\"{name}\\\" (line");
        assert!(
            theirs[n - 1][0].contains(&quoted),
            "fmpy accepts {name}: {:?}",
            theirs[n - 1]
        );
    }
    for i in 1..n - 2 {
        let fmpy_ok = theirs[i].is_empty();
        if fmpy_ok != ours[i] {
            disagreements.push(format!(
                "{}: ours {} fmpy {:?}",
                labels[i], ours[i], theirs[i]
            ));
        }
    }
    // fmpy applies FMI 3.0's rule to inputs and accepts an explicit initial="exact" there;
    // FMI 2.0 §2.2.7 says initial must not be provided for inputs (case D), so we are
    // stricter on exactly those two files and nowhere else.
    let expected: Vec<String> = ["discrete", "continuous"]
        .iter()
        .map(|v| format!("input-{v}-Some(Exact)-true: ours false fmpy []"))
        .collect();
    assert_eq!(disagreements, expected);
    let _ = std::fs::remove_dir_all(&d);
}
