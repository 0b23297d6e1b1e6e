//! `smartbeam cosim` on FMI 3.0 FMUs: the plant and controller exported as FMI 2.0 and
//! as FMI 3.0 from the same config and controller run the same model code below the
//! ABI, so every pair of them (2.0, 3.0, and both mixed pairs) must write the same
//! `cosim.csv` bit for bit. The CSV holds each number in its shortest round-trip form,
//! so equal text is equal bits.

use std::path::Path;
use std::process::Output;

use crate::common;
use common::smartbeam;
use smartbeam::export::FmiVersion;

fn ok(args: &[&str], cwd: &Path) -> Output {
    let o = smartbeam(args, cwd);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// The column `name` of a CSV text.
fn column(csv: &str, name: &str) -> Vec<f64> {
    let mut lines = csv.lines();
    let j = lines
        .next()
        .unwrap()
        .split(',')
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    lines
        .map(|l| l.split(',').nth(j).unwrap().parse().unwrap())
        .collect()
}

#[test]
fn fmi3_and_fmi2_pairs_cosimulate_bit_for_bit() {
    let dir = smartbeam::output::ScratchDir::new("test").unwrap();
    let d = dir.path();
    std::fs::write(d.join("my.toml"), "[beam]\nelements = 8\n").unwrap();
    ok(&["synth", "--config", "my.toml", "--out", "k"], d);
    for v in ["2", "3"] {
        ok(
            &[
                "export",
                "all",
                "--controller",
                "k/controller.json",
                "--fmi",
                v,
                "--platform",
                "linux64",
                "--out",
                &format!("v{v}"),
            ],
            d,
        );
    }
    // Each archive opens with its version's importer (which loads its binary from
    // binaries/linux64 or binaries/x86_64-linux).
    for (tag, version) in [("2", FmiVersion::Fmi2), ("3", FmiVersion::Fmi3)] {
        for name in ["SmartBeamPlant", "SmartBeamController"] {
            let fmu = smartbeam::cosim::open_fmu(d.join(format!("v{tag}/{name}.fmu"))).unwrap();
            assert_eq!(fmu.version(), version);
            assert_eq!(fmu.md().fmi_version, version.as_str());
        }
    }
    ok(&["wind", "--duration", "0.5", "--out", "w.csv"], d);
    let mut g = String::from("time [s],acceleration [m/s^2]\n");
    for k in 0..=500 {
        let t = k as f64 * 1e-3;
        g.push_str(&format!(
            "{t},{}\n",
            (std::f64::consts::TAU * 12.0 * t).sin()
        ));
    }
    std::fs::write(d.join("g.csv"), g).unwrap();

    let run = |plant: &str, controller: Option<&str>, out: &str| -> String {
        let plant = format!("v{plant}/SmartBeamPlant.fmu");
        let controller = controller.map(|c| format!("v{c}/SmartBeamController.fmu"));
        let mut args = vec![
            "cosim",
            "--plant",
            &plant,
            "--wind",
            "w.csv",
            "--ground-motion",
            "g.csv",
            "--duration",
            "0.3",
            "--out",
            out,
        ];
        if let Some(c) = &controller {
            args.extend(["--controller", c.as_str()]);
        }
        ok(&args, d);
        std::fs::read_to_string(d.join(out).join("cosim.csv")).unwrap()
    };
    let closed2 = run("2", Some("2"), "c22");
    // The record is not trivial: the wind deflects the tip, the controller acts.
    let n = closed2.lines().count() - 1;
    assert_eq!(n, 301);
    let w = column(&closed2, "w[8]");
    assert!(w.iter().any(|x| x.abs() > 1e-7), "no tip deflection");
    let u = column(&closed2, "u[1]");
    assert!(u.iter().any(|x| x.abs() > 1e-6), "no control voltage");
    for (plant, controller) in [("3", "3"), ("2", "3"), ("3", "2")] {
        let out = format!("c{plant}{controller}");
        let csv = run(plant, Some(controller), &out);
        assert!(
            csv == closed2,
            "plant FMI {plant}.0 with controller FMI {controller}.0 differs from the 2.0 pair"
        );
    }
    // The uncontrolled beam too.
    assert!(run("3", None, "o3") == run("2", None, "o2"));
}
