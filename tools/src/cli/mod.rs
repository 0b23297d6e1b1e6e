//! One module per `smartbeam` subcommand: an `Args` struct (clap) and a `run()`.

pub mod config;
pub mod cosim;
pub mod demo;
pub mod export;
pub mod ground_motion;
pub mod model;
pub mod robust;
pub mod synth;
pub mod weights;
pub mod wind;

/// The message of an error and its causes, `outer: cause: …`, leaving out a cause
/// whose text the message already ends with (error types that print their source
/// in their own message, as `std::io::Error` wrappers do, would otherwise show the
/// OS error twice).
pub fn error_chain(e: &anyhow::Error) -> String {
    let mut msg = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if msg.is_empty() {
            msg = text;
        } else if !msg.ends_with(&text) {
            msg.push_str(": ");
            msg.push_str(&text);
        }
    }
    msg
}

#[cfg(test)]
mod tests {
    #[test]
    fn an_os_error_is_shown_once() {
        let io = std::fs::read("/nonexistent/smartbeam").unwrap_err();
        let os = io.to_string();
        let e = anyhow::Error::new(crate::output::OutputError {
            action: "writing",
            path: "/nonexistent/smartbeam".into(),
            source: io,
        })
        .context("exporting");
        let msg = super::error_chain(&e);
        assert_eq!(msg.matches(&os).count(), 1, "{msg}");
        assert!(
            msg.starts_with("exporting: writing `/nonexistent/smartbeam`"),
            "{msg}"
        );
    }
}
