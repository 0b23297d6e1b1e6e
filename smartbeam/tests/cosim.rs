//! The co-simulation's pieces: opening FMUs and their errors, paths named by their
//! archive, the wind pressure at the communication points, the run's step count and
//! its CSV.

use smartbeam::cosim::{
    name_the_archive, open_fmu, CosimResult, CosimSpec, ImportError, WindPressure,
};
use smartbeam::wind::WindConfig;
use std::path::{Path, PathBuf};

#[test]
fn open_errors_name_the_file() {
    let e = open_fmu("/nonexistent/x.fmu").unwrap_err().to_string();
    assert!(
        e.contains("/nonexistent/x.fmu") && e.contains("open"),
        "{e}"
    );
    let dir = smartbeam::output::ScratchDir::new("test").unwrap();
    let bogus = dir.path().join("bogus.fmu");
    std::fs::write(&bogus, b"not a zip").unwrap();
    let e = open_fmu(&bogus).unwrap_err().to_string();
    assert!(e.contains("bogus.fmu") && e.contains("zip"), "{e}");
}

/// A zip holding only `modelDescription.xml` with the given text.
fn fmu_with_xml(dir: &Path, name: &str, xml: &str) -> PathBuf {
    use std::io::Write;
    let p = dir.join(name);
    let mut z = zip::ZipWriter::new(std::fs::File::create(&p).unwrap());
    z.start_file(
        "modelDescription.xml",
        zip::write::SimpleFileOptions::default(),
    )
    .unwrap();
    z.write_all(xml.as_bytes()).unwrap();
    z.finish().unwrap();
    p
}

#[test]
fn model_description_errors_come_from_the_reader() {
    let dir = smartbeam::output::ScratchDir::new("test").unwrap();
    // Malformed XML: the modeldescription reader's error, with the archive named.
    let p = fmu_with_xml(dir.path(), "bad.fmu", "<fmiModelDescription fmiVersion=");
    let e = open_fmu(&p).unwrap_err();
    assert!(matches!(e, ImportError::ModelDescription { .. }), "{e}");
    let e = e.to_string();
    assert!(
        e.contains("bad.fmu") && e.contains("modelDescription.xml"),
        "{e}"
    );
    // Wrong root element.
    let p = fmu_with_xml(dir.path(), "root.fmu", "<notAModel/>");
    let e = open_fmu(&p).unwrap_err().to_string();
    assert!(
        e.contains("root.fmu") && e.contains("fmiModelDescription"),
        "{e}"
    );
    // A well-formed Model Exchange-only description: no Co-Simulation interface.
    let xml = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{0}">
  <ModelExchange modelIdentifier="m"/>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="output"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="1"/></Outputs></ModelStructure>
</fmiModelDescription>"#;
    let p = fmu_with_xml(dir.path(), "me.fmu", xml);
    let e = open_fmu(&p).unwrap_err();
    assert!(matches!(e, ImportError::NotCoSimulation { .. }), "{e}");
    // A version neither importer reads is refused, naming it.
    let p = fmu_with_xml(
        dir.path(),
        "v1.fmu",
        r#"<fmiModelDescription fmiVersion="1.0" modelName="m"/>"#,
    );
    let e = open_fmu(&p).unwrap_err().to_string();
    assert!(
        e.contains("v1.fmu") && e.contains("fmiVersion=\"1.0\"") && e.contains("2.0 and 3.0"),
        "{e}"
    );
}

#[test]
fn unpacked_paths_are_named_by_their_archive() {
    let text = "resource `/tmp/.smartbeam-scratch-15680-2-fmu/resources/controller.json`: \
                /tmp/.smartbeam-scratch-15680-2-fmu/resources/controller.json: not valid";
    assert_eq!(
        name_the_archive(text, Path::new("out/K.fmu")),
        "resource `out/K.fmu!/resources/controller.json`: \
         out/K.fmu!/resources/controller.json: not valid"
    );
    assert_eq!(name_the_archive("no path", Path::new("k.fmu")), "no path");
}

#[test]
fn wind_pressure_holds_at_the_communication_points() {
    let cfg = WindConfig::default();
    let h = 1e-3;
    // Samples at k h for k = 0..=300, a different speed at each: 5 m/s + k cm/s.
    let speed = |k: usize| 5.0 + 0.01 * k as f64;
    let mut text = String::from("time,speed\n");
    for k in 0..=300 {
        text.push_str(&format!("{},{}\n", k as f64 * h, speed(k)));
    }
    let dir = smartbeam::output::ScratchDir::new("wind-test").unwrap();
    let p = dir.path().join("w.csv");
    std::fs::write(&p, &text).unwrap();
    let w = WindPressure::read(&p, h, &cfg).unwrap();
    assert_eq!(w.pressure.len(), 301);
    // ½ · 1.225 · 1.5 · 5² = 22.96875 Pa (to round-off: 1.225 is not exact in binary).
    assert!((w.pressure[0] - 22.96875).abs() < 1e-12);
    for (k, &pk) in w.pressure.iter().enumerate() {
        let want = 0.5 * 1.225 * 1.5 * speed(k) * speed(k);
        assert!((pk - want).abs() < 1e-12 * want, "k = {k}: {pk} vs {want}");
    }
    // Every communication point t_k = k h picks sample k (not k - 1 or k + 1),
    // and so does every time up to the next point.
    for k in 0..=300 {
        let t = k as f64 * h;
        assert_eq!(w.at(t), w.pressure[k], "k = {k}");
        assert_eq!(w.at(t + 0.999 * h), w.pressure[k], "k = {k} + h");
    }
    assert_eq!(w.at(-1.0), w.pressure[0]);
    assert_eq!(w.at(7.0), w.pressure[300]);
    // A point computed another way (accumulated) still lands on its sample.
    let acc: f64 = (0..200).map(|_| h).sum();
    assert_eq!(w.at(acc), w.pressure[200]);
    // Errors come from the wind reader and name the file; a bad step is refused.
    std::fs::write(&p, "time,speed\n0,1\n0,2\n").unwrap();
    let e = WindPressure::read(&p, h, &cfg).unwrap_err().to_string();
    assert!(
        e.contains("w.csv") && e.contains("does not increase"),
        "{e}"
    );
    let e = WindPressure::read(&p, 0.0, &cfg).unwrap_err().to_string();
    assert!(e.contains("step = 0"), "{e}");
}

#[test]
fn spec_checks_step_and_duration() {
    let mut s = CosimSpec::new("p.fmu", None);
    s.step = 1e-3;
    s.duration = 0.25;
    assert_eq!(s.n_steps().unwrap(), 250);
    s.step = 0.0;
    assert!(s.n_steps().unwrap_err().to_string().contains("step = 0"));
    s.step = 1e-3;
    s.duration = f64::NAN;
    assert!(s.n_steps().is_err());
}

#[test]
fn csv_round_trips_exactly() {
    let r = CosimResult {
        columns: vec!["time".into(), "w[1]".into()],
        data: vec![0.0, 0.1 + 0.2, 1e-3, -1.234_567_890_123_456_7e-300],
        rows: 2,
        loop_seconds: 0.0,
    };
    let text = r.to_csv();
    let back: Vec<f64> = text
        .lines()
        .skip(1)
        .flat_map(|l| {
            l.split(',')
                .map(|v| v.parse::<f64>().unwrap())
                .collect::<Vec<_>>()
        })
        .collect();
    assert_eq!(back, r.data);
    assert_eq!(
        r.column("w[1]").unwrap(),
        vec![0.1 + 0.2, -1.234_567_890_123_456_7e-300]
    );
}
