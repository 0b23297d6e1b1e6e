//! Who an FMU is: the names that the model crate, its cdylib crate, the packaged
//! archive and the exporter must agree on, kept in one value per FMU.
//!
//! ```text
//! <model_identifier>.fmu
//! ├── modelDescription.xml          modelName, modelIdentifier
//! ├── binaries/linux64/<model_identifier>.so   ← lib<cdylib_crate>.so of the cdylib crate
//! ├── resources/<resource_file>     read at fmi2Instantiate
//! └── documentation/index.html
//! ```
//!
//! The cdylib crate's name is checked against [`FmuIdentity::cdylib_crate`] at compile
//! time by [`crate::export_fmu2!`], so the exporter never looks for a library file that
//! the build does not produce.

/// The platform directory of FMI 2.0 binaries this project builds (FMI 2.0 §2.3).
pub const PLATFORM: &str = "linux64";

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

    /// `<modelIdentifier>.so`: the library's name inside the archive and in an install
    /// prefix.
    pub fn binary_file(&self) -> String {
        format!("{}.so", self.model_identifier)
    }

    /// `binaries/linux64/<modelIdentifier>.so`: the library's path inside the archive.
    pub fn binary_path_in_archive(&self) -> String {
        format!("binaries/{PLATFORM}/{}", self.binary_file())
    }

    /// `lib<cdylib_crate>.so`: the file cargo writes for the cdylib crate.
    pub fn cargo_cdylib_file(&self) -> String {
        format!("lib{}.so", self.cdylib_crate)
    }

    /// A builder for this FMU's modelDescription.xml holding what every FMU built on this
    /// crate declares: its names, the workspace package metadata, the Co-Simulation
    /// capabilities of [`crate::abi`] and the log categories of [`crate::LOG_CATEGORIES`].
    /// The model adds its description, units and variables.
    pub fn description_builder(&self) -> modeldescription::ModelDescriptionBuilder {
        let mut b =
            modeldescription::ModelDescriptionBuilder::new(self.model_name, self.model_identifier);
        package_metadata(&mut b);
        crate::abi::declare_capabilities(b.co_simulation_mut());
        for (name, desc) in crate::LOG_CATEGORIES {
            b.log_category(*name, *desc);
        }
        b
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
    let (a, b) = (a.as_bytes(), b.as_bytes());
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
        assert_eq!(ID.archive_file(), "ToyFmu.fmu");
        assert_eq!(ID.binary_path_in_archive(), "binaries/linux64/ToyFmu.so");
        assert_eq!(ID.cargo_cdylib_file(), "libtoy_cdylib.so");
    }

    #[test]
    fn const_str_eq_compares_bytes() {
        assert!(const_str_eq("abc", "abc"));
        assert!(!const_str_eq("abc", "abd"));
        assert!(!const_str_eq("abc", "ab"));
        assert!(const_str_eq("", ""));
    }
}
