//! How the tool prints an error chain.

#[test]
fn an_os_error_is_shown_once() {
    let io = std::fs::read("/nonexistent/smartbeam").unwrap_err();
    let os = io.to_string();
    let e = anyhow::Error::new(smartbeam::output::OutputError {
        action: "writing",
        path: "/nonexistent/smartbeam".into(),
        source: io,
    })
    .context("exporting");
    let msg = smartbeam_cli::cli::error_chain(&e);
    assert_eq!(msg.matches(&os).count(), 1, "{msg}");
    assert!(
        msg.starts_with("exporting: writing `/nonexistent/smartbeam`"),
        "{msg}"
    );
}
