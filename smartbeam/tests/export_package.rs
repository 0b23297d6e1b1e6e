//! Packing an FMU: the archive's layout for FMI 2.0 and 3.0 and its atomicity, the
//! refusals, the stamped model description and the generation date.

use fmi2::FmuIdentity;
use smartbeam::export::{
    date_and_time, package_fmu, stamped_description, ExportError, FmiVersion, Platform,
};
use std::io::Read;

const ID: FmuIdentity = FmuIdentity {
    model_name: "M",
    model_identifier: "M",
    cdylib_crate: "m_cdylib",
    resource_file: "m.txt",
};

#[test]
fn package_layout_and_atomicity() {
    let dir = smartbeam::output::ScratchDir::new("test").unwrap();
    let so = dir.path().join("x.so");
    std::fs::write(&so, b"\x7fELF fake").unwrap();
    let dll = dir.path().join("x.dll");
    std::fs::write(&dll, b"MZ fake").unwrap();
    let both = [
        (Platform::Linux64, so.clone()),
        (Platform::Win64, dll.clone()),
    ];
    let out = dir.path().join("out");
    let p = package_fmu(
        &ID,
        FmiVersion::Fmi2,
        &both,
        "<xml/>",
        &[("a/b.txt".into(), b"hi".to_vec())],
        "<html/>",
        &out,
    )
    .unwrap();
    assert_eq!(p, out.join("M.fmu"));
    let mut z = zip::ZipArchive::new(std::fs::File::open(&p).unwrap()).unwrap();
    let mut read = |name: &str| {
        let mut b = Vec::new();
        z.by_name(name).unwrap().read_to_end(&mut b).unwrap();
        b
    };
    assert_eq!(read("modelDescription.xml"), b"<xml/>");
    assert_eq!(read("binaries/linux64/M.so"), b"\x7fELF fake");
    assert_eq!(read("binaries/win64/M.dll"), b"MZ fake");
    assert_eq!(read("resources/a/b.txt"), b"hi");
    assert_eq!(read("documentation/index.html"), b"<html/>");
    // failure (bad resource name) leaves the old archive and no temp file behind
    let before = std::fs::read(&p).unwrap();
    let e = package_fmu(
        &ID,
        FmiVersion::Fmi2,
        &both,
        "<y/>",
        &[("../evil".into(), vec![])],
        "",
        &out,
    );
    assert!(e.unwrap_err().to_string().contains("../evil"));
    let names = smartbeam::output::entry_names(&out).unwrap();
    assert_eq!(names, ["M.fmu"]);
    assert_eq!(std::fs::read(&p).unwrap(), before);
    // missing library: clear error naming it, and no output directory made
    let out2 = dir.path().join("out2");
    let missing = [(Platform::Linux64, dir.path().join("nope.so"))];
    let e = package_fmu(&ID, FmiVersion::Fmi2, &missing, "", &[], "", &out2).unwrap_err();
    assert!(e.to_string().contains("nope.so"));
    assert!(!out2.exists());
    // a Linux library given for Windows, or no platform at all: refused, nothing written
    let swapped = [(Platform::Win64, so.clone())];
    let e = package_fmu(&ID, FmiVersion::Fmi2, &swapped, "", &[], "", &out2).unwrap_err();
    assert!(
        matches!(
            e,
            ExportError::WrongBinaryFormat {
                platform: Platform::Win64,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("x.so"), "{e}");
    assert!(matches!(
        package_fmu(&ID, FmiVersion::Fmi2, &[], "", &[], "", &out2),
        Err(ExportError::NoPlatform)
    ));
    assert!(!out2.exists());
    // FMI 3.0: the same archive with the FMI 3.0 platform tuples
    let p = package_fmu(&ID, FmiVersion::Fmi3, &both, "<x3/>", &[], "<h/>", &out2).unwrap();
    let z = zip::ZipArchive::new(std::fs::File::open(&p).unwrap()).unwrap();
    let mut names: Vec<&str> = z.file_names().collect();
    names.sort();
    assert_eq!(
        names,
        [
            "binaries/",
            "binaries/x86_64-linux/",
            "binaries/x86_64-linux/M.so",
            "binaries/x86_64-windows/",
            "binaries/x86_64-windows/M.dll",
            "documentation/",
            "documentation/index.html",
            "modelDescription.xml",
            "resources/",
        ]
    );
}

/// A description is packed only if it is of the version asked for and its
/// fingerprint is its content's; the date is stamped without changing the
/// fingerprint.
#[test]
fn stamped_description_checks_version_and_fingerprint() {
    let md = ID
        .description_builder_for(fmi2::Interfaces::ALL)
        .build()
        .unwrap();
    let xml2 = md.to_xml_string();
    let md3 = modeldescription::fmi3::from_fmi2(&md).unwrap().md;
    let xml3 = md3.to_xml_string();
    let date = "2023-11-14T22:13:20Z".to_string();
    let (packed, summary) = stamped_description(FmiVersion::Fmi3, &xml3, date.clone()).unwrap();
    assert!(packed.contains(r#"generationDateAndTime="2023-11-14T22:13:20Z""#));
    assert!(packed.contains(&md3.instantiation_token));
    assert_eq!(summary.version, FmiVersion::Fmi3);
    assert_eq!(summary.interfaces, ["Co-Simulation", "Model Exchange"]);
    let (packed, _) = stamped_description(FmiVersion::Fmi2, &xml2, date.clone()).unwrap();
    assert!(packed.contains(&md.guid));
    // the other version's XML, or a stale token: refused with the reason
    let e = stamped_description(FmiVersion::Fmi3, &xml2, date.clone()).unwrap_err();
    assert!(
        e.contains("FMI 3.0 modelDescription.xml does not read back"),
        "{e}"
    );
    let e = stamped_description(FmiVersion::Fmi2, &xml3, date.clone()).unwrap_err();
    assert!(
        e.contains("FMI 2.0 modelDescription.xml does not read back"),
        "{e}"
    );
    let stale = xml3.replace(r#"modelName="M""#, r#"modelName="N""#);
    let e = stamped_description(FmiVersion::Fmi3, &stale, date).unwrap_err();
    assert!(e.contains("instantiationToken"), "{e}");
}

#[test]
fn generation_date_honours_source_date_epoch() {
    assert_eq!(date_and_time(Some("1700000000")), "2023-11-14T22:13:20Z");
    let now = date_and_time(None);
    assert_eq!(date_and_time(Some("not a number")).len(), 20);
    assert_eq!(now.len(), 20);
    assert!(now.ends_with('Z'));
}
