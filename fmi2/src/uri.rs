//! Parsing of the `fmuResourceLocation` URI that FMI 2.0 passes to `fmi2Instantiate`.
//!
//! FMI 2.0 §2.1.5 says the location is a URI (RFC 3986), in practice a `file:` URI. Tools
//! differ in spelling: `file:///abs/path`, `file:/abs/path`, `file://localhost/abs/path`,
//! with or without a trailing slash, with reserved characters percent-encoded (`%20`).
//! A bare absolute path is also accepted (some importers pass one).
//!
//! On Windows the path of a `file:` URI starts with a drive letter (RFC 8089 Appendix E):
//! `file:///C:/dir`, `file:/C:/dir`, `file://localhost/C:/dir`, and the non-standard
//! `file://C:/dir` some importers write all mean `C:/dir`; `file://server/share/dir` is
//! the UNC path `\\server\share\dir`, and a bare `C:\dir` is accepted too. Which rules
//! apply is a [`PathStyle`]: [`resource_dir_from_uri`] uses the one of the platform it
//! was compiled for, and [`resource_dir_from_uri_in`] takes it as an argument, so both
//! rule sets are tested on any machine.

use std::path::PathBuf;

/// Why a resource location could not be turned into a local directory path.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ResourceUriError {
    /// The URI has a scheme other than `file`.
    #[error("fmuResourceLocation `{uri}`: unsupported scheme (only file: URIs are supported)")]
    UnsupportedScheme {
        /// The location as given.
        uri: String,
    },
    /// The URI names a remote host.
    #[error("fmuResourceLocation `{uri}`: remote host `{host}` is not supported")]
    RemoteHost {
        /// The location as given.
        uri: String,
        /// The host part.
        host: String,
    },
    /// A `%` escape is malformed or decodes to invalid UTF-8.
    #[error("fmuResourceLocation `{uri}`: invalid percent-encoding")]
    BadPercentEncoding {
        /// The location as given.
        uri: String,
    },
    /// The path is empty or relative.
    #[error("fmuResourceLocation `{uri}`: not an absolute path")]
    NotAbsolute {
        /// The location as given.
        uri: String,
    },
}

/// The file-system path rules a resource location is read with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PathStyle {
    /// POSIX: absolute paths start with `/`; a URI naming a host other than
    /// `localhost` is refused.
    Posix,
    /// Windows: absolute paths start with a drive letter (`C:/`) or are UNC paths
    /// (`//server/share`); a URI's host becomes the UNC server.
    Windows,
}

impl PathStyle {
    /// The rules of the platform this code was compiled for.
    pub const HOST: PathStyle = if cfg!(windows) {
        PathStyle::Windows
    } else {
        PathStyle::Posix
    };
}

/// Decodes `%XX` escapes (RFC 3986 §2.1) into bytes and then UTF-8.
pub fn percent_decode(s: &str) -> Option<String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes.get(i + 1..i + 3)?;
            let hex = std::str::from_utf8(hex).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// Turns an FMI 2.0 resource location into a local directory path by the rules of the
/// platform this code runs on (see [`resource_dir_from_uri_in`]).
pub fn resource_dir_from_uri(uri: &str) -> Result<PathBuf, ResourceUriError> {
    resource_dir_from_uri_in(uri, PathStyle::HOST).map(PathBuf::from)
}

/// Turns an FMI 2.0 resource location into a directory path of `style`, without a
/// trailing separator except for a root (`/`, `C:/`). Windows paths keep the URI's
/// forward slashes (the Windows API accepts both separators), UNC paths start with `//`.
pub fn resource_dir_from_uri_in(uri: &str, style: PathStyle) -> Result<String, ResourceUriError> {
    let err_abs = || ResourceUriError::NotAbsolute {
        uri: uri.to_string(),
    };
    let windows = style == PathStyle::Windows;
    // (UNC server, path) of the location.
    let (server, path_part) = if let Some(rest) = strip_prefix_ci(uri, "file:") {
        if let Some(after) = rest.strip_prefix("//") {
            // authority: everything up to the next '/'
            let (host, path) = match after.find('/') {
                Some(k) => (&after[..k], &after[k..]),
                None => (after, ""),
            };
            if host.is_empty() || host.eq_ignore_ascii_case("localhost") {
                (None, path)
            } else if windows && is_drive(host) {
                // `file://C:/dir`: the drive letter where the host belongs.
                (None, after)
            } else if windows {
                (Some(host), path)
            } else {
                return Err(ResourceUriError::RemoteHost {
                    uri: uri.to_string(),
                    host: host.to_string(),
                });
            }
        } else {
            (None, rest)
        }
    } else if uri.starts_with('/') || (windows && (is_drive_path(uri) || uri.starts_with('\\'))) {
        (None, uri)
    } else {
        return Err(ResourceUriError::UnsupportedScheme {
            uri: uri.to_string(),
        });
    };
    // A query or fragment has no meaning for a directory; RFC 3986 ends the path there.
    let path_part = path_part.split(['?', '#']).next().unwrap_or("");
    let decoded =
        percent_decode(path_part).ok_or_else(|| ResourceUriError::BadPercentEncoding {
            uri: uri.to_string(),
        })?;
    if !windows {
        if !decoded.starts_with('/') {
            return Err(err_abs());
        }
        let trimmed = decoded.trim_end_matches('/');
        return Ok(if trimmed.is_empty() { "/" } else { trimmed }.to_string());
    }
    let slashed = decoded.replace('\\', "/");
    let path = match server {
        Some(host) => {
            if !slashed.starts_with('/') || slashed.trim_matches('/').is_empty() {
                return Err(err_abs());
            }
            format!("//{host}{}", slashed.trim_end_matches('/'))
        }
        None => {
            // `/C:/dir` (the URI form) or `C:/dir` (a bare path): the drive begins the path.
            let local = match slashed.strip_prefix('/') {
                Some(rest) if is_drive_path(rest) => rest,
                _ => slashed.as_str(),
            };
            if is_drive_path(local) {
                let trimmed = local.trim_end_matches('/');
                if trimmed.len() == 2 {
                    format!("{trimmed}/")
                } else {
                    trimmed.to_string()
                }
            } else if local.starts_with("//") && local.len() > 2 {
                // A bare UNC path.
                local.trim_end_matches('/').to_string()
            } else {
                return Err(err_abs());
            }
        }
    };
    Ok(path)
}

/// `C:` (a drive letter and a colon, nothing else).
fn is_drive(s: &str) -> bool {
    let b = s.as_bytes();
    b.len() == 2 && b[0].is_ascii_alphabetic() && b[1] == b':'
}

/// `C:` or `C:/…` (a drive-absolute path; a drive-relative `C:dir` is not absolute).
fn is_drive_path(s: &str) -> bool {
    let b = s.as_bytes();
    b.len() >= 2
        && b[0].is_ascii_alphabetic()
        && b[1] == b':'
        && (b.len() == 2 || b[2] == b'/' || b[2] == b'\\')
}

fn strip_prefix_ci<'a>(s: &'a str, prefix: &str) -> Option<&'a str> {
    if s.len() >= prefix.len() && s[..prefix.len()].eq_ignore_ascii_case(prefix) {
        Some(&s[prefix.len()..])
    } else {
        None
    }
}

/// Builds the canonical `file:///…/` URI of a directory (percent-encoding what RFC 3986
/// does not allow in a path), the inverse of [`resource_dir_from_uri`].
pub fn uri_from_dir(dir: &std::path::Path) -> String {
    let mut s = String::from("file://");
    for b in dir.to_string_lossy().bytes() {
        if b.is_ascii_alphanumeric() || b"/-._~!$&'()*+,;=:@".contains(&b) {
            s.push(b as char);
        } else {
            s.push_str(&format!("%{b:02X}"));
        }
    }
    if !s.ends_with('/') {
        s.push('/');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(s: &str) -> PathBuf {
        resource_dir_from_uri(s).unwrap()
    }

    #[test]
    fn accepts_all_file_uri_spellings() {
        let want = PathBuf::from("/tmp/fmu x/resources");
        assert_eq!(p("file:///tmp/fmu%20x/resources"), want);
        assert_eq!(p("file:///tmp/fmu%20x/resources/"), want);
        assert_eq!(p("file:/tmp/fmu%20x/resources"), want);
        assert_eq!(p("file:/tmp/fmu%20x/resources/"), want);
        assert_eq!(p("file://localhost/tmp/fmu%20x/resources/"), want);
        assert_eq!(p("FILE://LOCALHOST/tmp/fmu%20x/resources"), want);
        assert_eq!(p("/tmp/fmu x/resources/"), want);
        assert_eq!(p("file:///"), PathBuf::from("/"));
        assert_eq!(p("file:///a%2Fb%25c"), PathBuf::from("/a/b%c"));
    }

    #[test]
    fn rejects_bad_locations() {
        assert!(matches!(
            resource_dir_from_uri("http://x/y"),
            Err(ResourceUriError::UnsupportedScheme { .. })
        ));
        assert!(matches!(
            resource_dir_from_uri("file://server/share"),
            Err(ResourceUriError::RemoteHost { .. })
        ));
        assert!(matches!(
            resource_dir_from_uri("file:///a%2"),
            Err(ResourceUriError::BadPercentEncoding { .. })
        ));
        assert!(matches!(
            resource_dir_from_uri("file:///a%ff"),
            Err(ResourceUriError::BadPercentEncoding { .. })
        ));
        assert!(matches!(
            resource_dir_from_uri("file:relative/x"),
            Err(ResourceUriError::NotAbsolute { .. })
        ));
    }

    fn win(s: &str) -> Result<String, ResourceUriError> {
        resource_dir_from_uri_in(s, PathStyle::Windows)
    }

    #[test]
    fn windows_drive_letter_uris() {
        let want = "C:/Program Files/fmu x/resources";
        for uri in [
            "file:///C:/Program%20Files/fmu%20x/resources",
            "file:///C:/Program%20Files/fmu%20x/resources/",
            "file:/C:/Program%20Files/fmu%20x/resources",
            "file://localhost/C:/Program%20Files/fmu%20x/resources/",
            "file://C:/Program%20Files/fmu%20x/resources",
            "file:///C:%5CProgram%20Files%5Cfmu%20x%5Cresources",
            "C:\\Program Files\\fmu x\\resources\\",
            "C:/Program Files/fmu x/resources",
        ] {
            assert_eq!(win(uri).unwrap(), want, "{uri}");
        }
        assert_eq!(win("file:///z:/").unwrap(), "z:/");
        assert_eq!(win("file:///Z:").unwrap(), "Z:/");
    }

    #[test]
    fn windows_unc_uris() {
        assert_eq!(
            win("file://server/share/fmu%20x/resources/").unwrap(),
            "//server/share/fmu x/resources"
        );
        assert_eq!(win("\\\\server\\share\\res").unwrap(), "//server/share/res");
        assert!(matches!(
            win("file://server/"),
            Err(ResourceUriError::NotAbsolute { .. })
        ));
    }

    #[test]
    fn windows_rejects_what_is_not_absolute() {
        for uri in [
            "file:///tmp/res",
            "file:relative/x",
            "file:///C:relative",
            "/tmp/x",
        ] {
            assert!(
                matches!(win(uri), Err(ResourceUriError::NotAbsolute { .. })),
                "{uri}: {:?}",
                win(uri)
            );
        }
        assert!(matches!(
            win("http://x/y"),
            Err(ResourceUriError::UnsupportedScheme { .. })
        ));
        assert!(matches!(
            win("file:///C:/a%2"),
            Err(ResourceUriError::BadPercentEncoding { .. })
        ));
    }

    #[test]
    fn posix_style_refuses_drive_letters_as_hosts() {
        let posix = |s: &str| resource_dir_from_uri_in(s, PathStyle::Posix);
        assert!(matches!(
            posix("file://C:/x"),
            Err(ResourceUriError::RemoteHost { .. })
        ));
        assert!(matches!(
            posix("C:/x"),
            Err(ResourceUriError::UnsupportedScheme { .. })
        ));
    }

    #[test]
    fn uri_round_trip() {
        let d = std::path::Path::new("/tmp/a b/ü%/res");
        assert_eq!(resource_dir_from_uri(&uri_from_dir(d)).unwrap(), d);
    }
}
