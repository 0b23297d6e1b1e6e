//! `modeldescription`: FMI 2.0 `modelDescription.xml` as Rust types.
