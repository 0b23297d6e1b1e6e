//! The HTML report: escaping, tables, number formats.

use smartbeam_cli::report::*;

#[test]
fn html_escapes_and_has_tables() {
    let r = Report {
        title: "a<b".into(),
        provenance: vec![("version".into(), "0.1.0".into())],
        sections: vec![Section {
            title: "Results".into(),
            blocks: vec![
                Block::KeyValue {
                    id: "summary".into(),
                    rows: vec![("γ".into(), "0.5".into())],
                },
                Block::Table(Table {
                    id: "nodes".into(),
                    head: vec!["node".into(), "peak [mm]".into()],
                    rows: vec![vec!["w[1]".into(), mm(2e-4)]],
                }),
                Block::Text("x < y".into()),
            ],
        }],
        figures: vec![Figure {
            src: "f.png".into(),
            title: "Tip deflection".into(),
            caption: "paper Fig. 11".into(),
        }],
        files: vec![],
        appendix: vec![Section {
            title: "Timing".into(),
            blocks: vec![],
        }],
    };
    let h = r.to_html();
    assert!(
        h.contains("<h1>a&lt;b</h1>") && h.contains("x &lt; y"),
        "{h}"
    );
    assert!(
        h.contains("<td>0.2000</td>") && h.contains("src=\"f.png\""),
        "{h}"
    );
    assert!(
        h.contains("id=\"provenance\"") && h.contains("Appendix A: Timing"),
        "{h}"
    );
    let n = NodeStats {
        name: "w[1]".into(),
        peak_open: 2.0,
        peak_closed: 0.5,
        rms_open: 1.0,
        rms_closed: 0.25,
    };
    assert_eq!(n.rms_reduction_pct(), 75.0);
    assert_eq!(n.peak_reduction_pct(), 75.0);
}

#[test]
fn significant_digits_in_fixed_point() {
    let cases = [
        (0.015234, 4, "0.01523"),
        (204.66, 4, "204.7"),
        (12.0897, 4, "12.09"),
        (1234.6, 4, "1235"),
        (98765.4, 4, "98765"),
        (9.99996, 4, "10.00"),
        (0.099996, 4, "0.1000"),
        (-0.5, 3, "-0.500"),
        (0.0, 4, "0"),
    ];
    for (v, d, want) in cases {
        assert_eq!(sig(v, d), want, "{v}");
    }
    assert_eq!(mm(1.234567e-4), "0.1235");
}
