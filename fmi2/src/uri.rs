//! Parsing of the `fmuResourceLocation` URI that FMI 2.0 passes to `fmi2Instantiate`.
//!
//! FMI 2.0 §2.1.5 says the location is a URI (RFC 3986), in practice a `file:` URI. Tools
//! differ in spelling: `file:///abs/path`, `file:/abs/path`, `file://localhost/abs/path`,
//! with or without a trailing slash, with reserved characters percent-encoded (`%20`).
//! A bare absolute path is also accepted (some importers pass one).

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

/// Turns an FMI 2.0 resource location into a local directory path (no trailing slash,
/// except for the root `/`).
pub fn resource_dir_from_uri(uri: &str) -> Result<PathBuf, ResourceUriError> {
    let err_abs = || ResourceUriError::NotAbsolute {
        uri: uri.to_string(),
    };
    let path_part = if let Some(rest) = strip_prefix_ci(uri, "file:") {
        if let Some(after) = rest.strip_prefix("//") {
            // authority: everything up to the next '/'
            let (host, path) = match after.find('/') {
                Some(k) => (&after[..k], &after[k..]),
                None => (after, ""),
            };
            if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
                return Err(ResourceUriError::RemoteHost {
                    uri: uri.to_string(),
                    host: host.to_string(),
                });
            }
            path
        } else {
            rest
        }
    } else if uri.starts_with('/') {
        uri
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
    if !decoded.starts_with('/') {
        return Err(err_abs());
    }
    let trimmed = decoded.trim_end_matches('/');
    Ok(PathBuf::from(if trimmed.is_empty() {
        "/"
    } else {
        trimmed
    }))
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

    #[test]
    fn uri_round_trip() {
        let d = std::path::Path::new("/tmp/a b/ü%/res");
        assert_eq!(resource_dir_from_uri(&uri_from_dir(d)).unwrap(), d);
    }
}
