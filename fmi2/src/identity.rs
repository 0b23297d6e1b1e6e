//! Who an FMU is: the names that the model crate, its cdylib crate, the packaged
//! archive and the exporter must agree on, kept in one value per FMU.
//!
//! ```text
//! <model_identifier>.fmu
//! ├── modelDescription.xml          modelName, modelIdentifier
//! ├── binaries/linux64/<model_identifier>.so   ← lib<cdylib_crate>.so of the cdylib crate
//! ├── binaries/win64/<model_identifier>.dll   ← <cdylib_crate>.dll (x86_64-pc-windows-gnu)
//! ├── resources/<resource_file>     read at fmi2Instantiate
//! └── documentation/index.html
//! ```
//!
//! An FMI 3.0 archive of the same FMU ([`FmiVersion::Fmi3`]) has the same names with the
//! FMI 3.0 platform tuples (`binaries/x86_64-linux/`, `binaries/x86_64-windows/`) and the
//! library of the FMI 3.0 cdylib crate, [`FmuIdentity::cdylib3_crate`].
//!
//! The cdylib crate's name is checked against [`FmuIdentity::cdylib_crate`] at compile
//! time by [`crate::export_fmu2!`], so the exporter never looks for a library file that
//! the build does not produce.

/// A platform an FMU carries a binary for (FMI 2.0 §2.3: `binaries/<platform>/`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Platform {
    /// 64-bit Linux: `binaries/linux64/<id>.so`, built for `x86_64-unknown-linux-gnu`.
    Linux64,
    /// 64-bit Windows: `binaries/win64/<id>.dll`, built for `x86_64-pc-windows-gnu`.
    Win64,
}

impl Platform {
    /// Every platform the product build makes, in archive order.
    pub const ALL: [Platform; 2] = [Platform::Linux64, Platform::Win64];

    /// The platform this code was compiled for: the one whose libraries it can load.
    pub const HOST: Platform = if cfg!(windows) {
        Platform::Win64
    } else {
        Platform::Linux64
    };

    /// The FMI 2.0 platform directory name: `linux64`, `win64`.
    pub const fn fmi2_dir(self) -> &'static str {
        match self {
            Platform::Linux64 => "linux64",
            Platform::Win64 => "win64",
        }
    }

    /// The FMI 3.0 platform tuple (FMI 3.0 §2.5.1.4, `binaries/<tuple>/`):
    /// `x86_64-linux`, `x86_64-windows`.
    pub const fn fmi3_dir(self) -> &'static str {
        match self {
            Platform::Linux64 => "x86_64-linux",
            Platform::Win64 => "x86_64-windows",
        }
    }

    /// The platform of an FMI 3.0 platform tuple (`x86_64-linux`, `x86_64-windows`).
    pub fn from_fmi3_dir(name: &str) -> Option<Platform> {
        Platform::ALL.into_iter().find(|p| p.fmi3_dir() == name)
    }

    /// The shared-library file extension: `so`, `dll`.
    pub const fn library_extension(self) -> &'static str {
        match self {
            Platform::Linux64 => "so",
            Platform::Win64 => "dll",
        }
    }

    /// The Rust target triple the platform's libraries are built for.
    pub const fn rust_target(self) -> &'static str {
        match self {
            Platform::Linux64 => "x86_64-unknown-linux-gnu",
            Platform::Win64 => "x86_64-pc-windows-gnu",
        }
    }

    /// The platform of an FMI 2.0 directory name (`linux64`, `win64`).
    pub fn from_fmi2_dir(name: &str) -> Option<Platform> {
        Platform::ALL.into_iter().find(|p| p.fmi2_dir() == name)
    }
}

impl std::fmt::Display for Platform {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.fmi2_dir())
    }
}

/// The FMI standard version an FMU archive is packed for: it decides the platform
/// directories under `binaries/`, the library packed (the FMI 2.0 or the FMI 3.0 cdylib)
/// and the modelDescription.xml schema.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum FmiVersion {
    /// FMI 2.0: `binaries/linux64/`, `binaries/win64/`, the `fmi2*` C API.
    Fmi2,
    /// FMI 3.0: `binaries/x86_64-linux/`, `binaries/x86_64-windows/`, the `fmi3*` C API.
    Fmi3,
}

impl FmiVersion {
    /// Both versions, oldest first.
    pub const ALL: [FmiVersion; 2] = [FmiVersion::Fmi2, FmiVersion::Fmi3];

    /// The `fmiVersion` attribute of the version's modelDescription.xml: `2.0`, `3.0`.
    pub const fn as_str(self) -> &'static str {
        match self {
            FmiVersion::Fmi2 => "2.0",
            FmiVersion::Fmi3 => "3.0",
        }
    }

    /// The directory of `platform`'s binaries under `binaries/` in this version's
    /// archives ([`Platform::fmi2_dir`], [`Platform::fmi3_dir`]).
    pub const fn platform_dir(self, platform: Platform) -> &'static str {
        match self {
            FmiVersion::Fmi2 => platform.fmi2_dir(),
            FmiVersion::Fmi3 => platform.fmi3_dir(),
        }
    }
}

impl std::fmt::Display for FmiVersion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "FMI {}", self.as_str())
    }
}

/// The platform directory of the FMI 2.0 binaries this build can load (FMI 2.0 §2.3).
pub const PLATFORM: &str = Platform::HOST.fmi2_dir();

/// The fixed names of one FMU (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FmuIdentity {
    /// `modelName` in modelDescription.xml.
    pub model_name: &'static str,
    /// `modelIdentifier`: the archive's and the shared library's file stem.
    pub model_identifier: &'static str,
    /// The crate name (`CARGO_CRATE_NAME`) of the cdylib crate that exports the C ABI.
    pub cdylib_crate: &'static str,
    /// The file under `resources/` the model reads at fmi2Instantiate.
    pub resource_file: &'static str,
}

impl FmuIdentity {
    /// `<modelIdentifier>.fmu`.
    pub fn archive_file(&self) -> String {
        format!("{}.fmu", self.model_identifier)
    }

    /// `<modelIdentifier>.so` / `.dll`: the library's name inside the archive and in an
    /// install prefix.
    pub fn binary_file(&self, platform: Platform) -> String {
        format!("{}.{}", self.model_identifier, platform.library_extension())
    }

    /// `binaries/<platform>/<modelIdentifier>.<ext>`: the library's path inside the
    /// archive.
    pub fn binary_path_in_archive(&self, platform: Platform) -> String {
        self.binary_path_in_archive_for(FmiVersion::Fmi2, platform)
    }

    /// `binaries/<tuple>/<modelIdentifier>.<ext>`: the library's path inside an FMI 3.0
    /// archive.
    pub fn fmi3_binary_path_in_archive(&self, platform: Platform) -> String {
        self.binary_path_in_archive_for(FmiVersion::Fmi3, platform)
    }

    /// `binaries/<dir>/<modelIdentifier>.<ext>` in a `version` archive, `<dir>` the
    /// version's platform directory ([`FmiVersion::platform_dir`]).
    pub fn binary_path_in_archive_for(&self, version: FmiVersion, platform: Platform) -> String {
        format!(
            "binaries/{}/{}",
            version.platform_dir(platform),
            self.binary_file(platform)
        )
    }

    /// The file cargo writes for the cdylib crate: `lib<cdylib_crate>.so` on Linux,
    /// `<cdylib_crate>.dll` on Windows.
    pub fn cargo_cdylib_file(&self, platform: Platform) -> String {
        cargo_library_file(self.cdylib_crate, platform)
    }

    /// The crate name of the FMI 3.0 cdylib crate: [`Self::cdylib_crate`] followed by
    /// `3` (`fmu_plant_cdylib3`), checked at compile time by `fmi3::export_fmu3!`.
    pub fn cdylib3_crate(&self) -> String {
        format!("{}3", self.cdylib_crate)
    }

    /// Whether `name` is [`Self::cdylib3_crate`] (usable in constants).
    pub const fn is_cdylib3_crate(&self, name: &str) -> bool {
        match name.as_bytes().split_last() {
            Some((b'3', stem)) => const_bytes_eq(stem, self.cdylib_crate.as_bytes()),
            _ => false,
        }
    }

    /// The file cargo writes for the FMI 3.0 cdylib crate: `lib<cdylib_crate>3.so`,
    /// `<cdylib_crate>3.dll`.
    pub fn cargo_cdylib3_file(&self, platform: Platform) -> String {
        cargo_library_file(&self.cdylib3_crate(), platform)
    }

    /// The file cargo writes for the `version` library: [`Self::cargo_cdylib_file`] or
    /// [`Self::cargo_cdylib3_file`].
    pub fn cargo_cdylib_file_for(&self, version: FmiVersion, platform: Platform) -> String {
        match version {
            FmiVersion::Fmi2 => self.cargo_cdylib_file(platform),
            FmiVersion::Fmi3 => self.cargo_cdylib3_file(platform),
        }
    }

    /// A builder for this FMU's modelDescription.xml holding what every FMU built on this
    /// crate declares: its names, the workspace package metadata, the Co-Simulation
    /// capabilities of [`crate::abi`] and the log categories of [`crate::LOG_CATEGORIES`].
    /// The model adds its description, units and variables.
    pub fn description_builder(&self) -> modeldescription::ModelDescriptionBuilder {
        self.description_builder_for(crate::Interfaces::CO_SIMULATION)
    }

    /// [`Self::description_builder`] for a model offering `interfaces`: a
    /// `ModelExchange` element beside `CoSimulation` if it offers Model Exchange, and
    /// `providesDirectionalDerivative="true"` in both if it offers partial derivatives.
    pub fn description_builder_for(
        &self,
        interfaces: crate::Interfaces,
    ) -> modeldescription::ModelDescriptionBuilder {
        let mut b =
            modeldescription::ModelDescriptionBuilder::new(self.model_name, self.model_identifier);
        package_metadata(&mut b);
        crate::abi::declare_interfaces(&mut b, interfaces);
        for (name, desc) in crate::LOG_CATEGORIES {
            b.log_category(*name, *desc);
        }
        b
    }
}

/// The file cargo writes for the cdylib crate `crate_name`: `lib<crate_name>.so` on
/// Linux, `<crate_name>.dll` on Windows.
fn cargo_library_file(crate_name: &str, platform: Platform) -> String {
    match platform {
        Platform::Linux64 => format!("lib{crate_name}.so"),
        Platform::Win64 => format!("{crate_name}.dll"),
    }
}

/// The workspace package metadata every smartbeam FMU carries in its
/// modelDescription.xml (`Cargo.toml`'s `[workspace.package]`, inherited by all crates):
/// `author`, `version`, `copyright`, `license` and `generationTool`.
fn package_metadata(b: &mut modeldescription::ModelDescriptionBuilder) {
    let authors = env!("CARGO_PKG_AUTHORS").replace(':', ", ");
    b.author(authors.clone())
        .version(env!("CARGO_PKG_VERSION"))
        .copyright(format!("Copyright (c) {authors}"))
        .license(env!("CARGO_PKG_LICENSE"))
        .generation_tool(concat!("smartbeam ", env!("CARGO_PKG_VERSION")));
}

/// Byte-wise string equality usable in constants (for the compile-time crate-name
/// check of [`crate::export_fmu2!`]).
pub const fn const_str_eq(a: &str, b: &str) -> bool {
    const_bytes_eq(a.as_bytes(), b.as_bytes())
}

/// Byte-slice equality usable in constants (the crate-name checks of both versions).
const fn const_bytes_eq(a: &[u8], b: &[u8]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    const ID: FmuIdentity = FmuIdentity {
        model_name: "Toy",
        model_identifier: "ToyFmu",
        cdylib_crate: "toy_cdylib",
        resource_file: "toy.toml",
    };

    #[test]
    fn file_names_follow_the_fmi_layout() {
        use Platform::{Linux64, Win64};
        let names = [
            (ID.archive_file(), "ToyFmu.fmu"),
            (
                ID.binary_path_in_archive(Linux64),
                "binaries/linux64/ToyFmu.so",
            ),
            (
                ID.binary_path_in_archive(Win64),
                "binaries/win64/ToyFmu.dll",
            ),
            (ID.cargo_cdylib_file(Linux64), "libtoy_cdylib.so"),
            (ID.cargo_cdylib_file(Win64), "toy_cdylib.dll"),
            (
                ID.fmi3_binary_path_in_archive(Linux64),
                "binaries/x86_64-linux/ToyFmu.so",
            ),
            (
                ID.fmi3_binary_path_in_archive(Win64),
                "binaries/x86_64-windows/ToyFmu.dll",
            ),
        ];
        for (got, want) in names {
            assert_eq!(got, want);
        }
        assert_eq!(Platform::from_fmi2_dir("win64"), Some(Win64));
        assert_eq!(Platform::from_fmi2_dir("darwin64"), None);
        assert_eq!(Platform::from_fmi3_dir("x86_64-windows"), Some(Win64));
        assert_eq!(Platform::from_fmi3_dir("linux64"), None);
    }

    /// Each version's paths and files are the ones its own helpers give.
    #[test]
    fn versioned_names_pick_the_version_layout() {
        use FmiVersion::{Fmi2, Fmi3};
        use Platform::{Linux64, Win64};
        let names = [
            (
                ID.binary_path_in_archive_for(Fmi2, Win64),
                "binaries/win64/ToyFmu.dll",
            ),
            (
                ID.binary_path_in_archive_for(Fmi3, Linux64),
                "binaries/x86_64-linux/ToyFmu.so",
            ),
            (ID.cargo_cdylib_file_for(Fmi2, Linux64), "libtoy_cdylib.so"),
            (ID.cargo_cdylib_file_for(Fmi3, Win64), "toy_cdylib3.dll"),
            (Fmi3.platform_dir(Win64).to_string(), "x86_64-windows"),
            (Fmi2.platform_dir(Linux64).to_string(), "linux64"),
            (Fmi3.to_string(), "FMI 3.0"),
            (Fmi2.as_str().to_string(), "2.0"),
        ];
        for (got, want) in names {
            assert_eq!(got, want);
        }
    }

    /// A Co-Simulation-only model's builder declares no `ModelExchange` element and no
    /// directional derivatives; a model offering everything gets both interfaces with
    /// the flag set in each.
    #[test]
    fn builders_declare_the_offered_interfaces() {
        let cs = ID.description_builder().build().unwrap();
        assert!(cs.model_exchange.is_none());
        let flags = &cs.co_simulation.as_ref().unwrap().capabilities;
        assert_eq!(flags.provides_directional_derivative, Some(false));
        let xml = cs.to_xml_string();
        assert!(!xml.contains("ModelExchange"));
        assert!(xml.contains(r#"providesDirectionalDerivative="false""#));
        let all = ID
            .description_builder_for(crate::Interfaces::ALL)
            .build()
            .unwrap();
        let me = all.model_exchange.as_ref().unwrap();
        assert_eq!(me.model_identifier, "ToyFmu");
        assert_eq!(me.capabilities.provides_directional_derivative, Some(true));
        assert_eq!(me.completed_integrator_step_not_needed, Some(true));
        let cs = all.co_simulation.as_ref().unwrap();
        assert_eq!(cs.capabilities.provides_directional_derivative, Some(true));
    }

    #[test]
    fn const_str_eq_compares_bytes() {
        assert!(const_str_eq("abc", "abc"));
        assert!(!const_str_eq("abc", "abd"));
        assert!(!const_str_eq("abc", "ab"));
        assert!(const_str_eq("", ""));
    }

    #[test]
    fn cdylib3_crate_is_the_cdylib_crate_and_3() {
        assert!(ID.is_cdylib3_crate("toy_cdylib3"));
        assert!(!ID.is_cdylib3_crate("toy_cdylib"));
        assert!(!ID.is_cdylib3_crate("toy_cdylib2"));
        assert!(!ID.is_cdylib3_crate("toy_cdylib33"));
        assert!(!ID.is_cdylib3_crate("toy_cdylia3"));
        assert!(!ID.is_cdylib3_crate(""));
        assert_eq!(ID.cdylib3_crate(), "toy_cdylib3");
    }
}
