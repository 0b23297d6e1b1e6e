//! An FMU's documentation page: every variable with its unit, escaped text, and the
//! FMI 3.0 page's arrays, token, interfaces and platform tuples.

use modeldescription::{BaseUnit, ModelDescriptionBuilder, ScalarVariable, Unit};
use smartbeam::export::docs::{index_html, DocExtras, Summary};
use smartbeam::export::Platform;

#[test]
fn page_lists_every_variable_with_its_unit_and_escapes_text() {
    let mut b = ModelDescriptionBuilder::new("M<1>", "M");
    for (u, m) in [("m", 1), ("V", 2)] {
        b.unit(Unit::si(
            u,
            BaseUnit {
                m,
                ..Default::default()
            },
        ));
    }
    b.add_variable(ScalarVariable::real("x", 0).input().start(0.5).unit("m"));
    b.add_variable(
        ScalarVariable::real("y", 1)
            .output()
            .unit("V")
            .description("a & b"),
    );
    let md = b.build().unwrap();
    let page = index_html(
        &Summary::from(&md),
        &DocExtras {
            equations_html: "<p>x' = -x</p>",
            blocks: vec![("Configuration", "a = \"<b>\"".into())],
            platforms: &Platform::ALL,
        },
    );
    assert!(page.contains("<h1>M&lt;1&gt;</h1>"));
    assert!(page.contains("<td>x</td><td>0</td><td>Real</td><td>input</td>"));
    assert!(page.contains("<td>m</td><td>5e-1</td>"));
    assert!(page.contains("<td>V</td>"));
    assert!(page.contains("a &amp; b"));
    assert!(page.contains("<p>x' = -x</p>"));
    assert!(page.contains("a = &quot;&lt;b&gt;&quot;"));
    assert!(page.contains(&md.guid));
    assert!(page.contains("<tr><th>FMI version</th><td>2.0</td></tr>"));
    assert!(page.contains("<tr><th>interfaces</th><td>Co-Simulation</td></tr>"));
    assert!(page.contains("<td>linux64</td><td><code>binaries/linux64/M.so</code>"));
}

/// The FMI 3.0 page of the same model: arrays with their size and every element's
/// start, the instantiation token, both interfaces, the FMI 3.0 platform tuples.
#[test]
fn fmi3_page_shows_arrays_token_interfaces_and_tuples() {
    let mut b = fmi2::FmuIdentity {
        model_name: "M",
        model_identifier: "Mid",
        cdylib_crate: "m_cdylib",
        resource_file: "m.txt",
    }
    .description_builder_for(fmi2::Interfaces::ALL);
    b.unit(Unit::si(
        "m",
        BaseUnit {
            m: 1,
            ..Default::default()
        },
    ));
    for (k, start) in [(1, 0.5), (2, 0.25)] {
        b.add_variable(
            ScalarVariable::real(format!("x[{k}]"), k - 1)
                .input()
                .start(start)
                .unit("m"),
        );
    }
    b.add_variable(ScalarVariable::real("y", 2).output().unit("m"));
    let md = b.build().unwrap();
    let md3 = modeldescription::fmi3::from_fmi2(&md).unwrap().md;
    let page = index_html(
        &Summary::from(&md3),
        &DocExtras {
            equations_html: "",
            blocks: vec![],
            platforms: &Platform::ALL,
        },
    );
    assert!(
        page.contains("<tr><th>FMI version</th><td>3.0</td></tr>"),
        "{page}"
    );
    assert!(page.contains("<tr><th>interfaces</th><td>Co-Simulation, Model Exchange</td></tr>"));
    assert!(page.contains(&format!(
        "<tr><th>instantiation token</th><td>{}</td></tr>",
        md3.instantiation_token
    )));
    assert!(
        page.contains(
            "<tr><td>x</td><td>1</td><td>Float64[2]</td><td>input</td><td>continuous</td>\
         <td>m</td><td>5e-1 2.5e-1</td>"
        ),
        "{page}"
    );
    assert!(page.contains("<td>time</td><td>0</td><td>Float64</td><td>independent</td>"));
    assert!(page.contains("<code>binaries/x86_64-linux/Mid.so</code>"));
    assert!(page.contains("<code>binaries/x86_64-windows/Mid.dll</code>"));
}
