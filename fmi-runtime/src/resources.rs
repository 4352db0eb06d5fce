//! fmuResourceLocation (a URI) to a local path.

use std::path::PathBuf;

/// Why a resource location gives no path.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum LocationError {
    /// Not a `file:` URI (and not a plain absolute path either).
    #[error("not a file: URI: {0:?}")]
    NotAFileUri(String),
    /// A `file://host/...` URI naming a host other than `localhost`.
    #[error("file URI names a remote host: {0:?}")]
    RemoteHost(String),
    /// A `%` not followed by two hexadecimal digits.
    #[error("bad percent encoding in {0:?}")]
    BadPercentEncoding(String),
}

/// Parses what a master passes as fmuResourceLocation:
/// `file:///abs/path/resources`, `file://localhost/abs/path`, `file:/abs/path/resources/`, with or
/// without the trailing slash, percent-encoded; a plain absolute path is accepted too (some
/// masters pass one). An empty string means no location (`Ok(None)`). The trailing slash is
/// removed (except for the root itself).
pub fn parse_resource_location(location: &str) -> Result<Option<PathBuf>, LocationError> {
    if location.is_empty() {
        return Ok(None);
    }
    let path_part = if let Some(rest) = strip_prefix_ignore_case(location, "file:") {
        if let Some(after) = rest.strip_prefix("//") {
            // file://<authority><path>
            let (host, path) = match after.find('/') {
                Some(i) => (&after[..i], &after[i..]),
                None => (after, ""),
            };
            if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
                return Err(LocationError::RemoteHost(location.to_string()));
            }
            if path.is_empty() {
                return Err(LocationError::NotAFileUri(location.to_string()));
            }
            path
        } else if rest.starts_with('/') {
            rest
        } else {
            return Err(LocationError::NotAFileUri(location.to_string()));
        }
    } else if location.starts_with('/') {
        location
    } else {
        return Err(LocationError::NotAFileUri(location.to_string()));
    };
    // A query or fragment has no meaning for a folder; drop it as a URI parser would.
    let path_part = path_part.split(['?', '#']).next().unwrap_or(path_part);
    let mut bytes = percent_decode(path_part)
        .ok_or_else(|| LocationError::BadPercentEncoding(location.to_string()))?;
    while bytes.len() > 1 && bytes.last() == Some(&b'/') {
        bytes.pop();
    }
    Ok(Some(bytes_to_path(bytes)))
}

fn strip_prefix_ignore_case<'a>(s: &'a str, prefix: &str) -> Option<&'a str> {
    if s.len() >= prefix.len()
        && s.is_char_boundary(prefix.len())
        && s[..prefix.len()].eq_ignore_ascii_case(prefix)
    {
        Some(&s[prefix.len()..])
    } else {
        None
    }
}

fn hex(b: u8) -> Option<u8> {
    match b {
        b'0'..=b'9' => Some(b - b'0'),
        b'a'..=b'f' => Some(b - b'a' + 10),
        b'A'..=b'F' => Some(b - b'A' + 10),
        _ => None,
    }
}

fn percent_decode(s: &str) -> Option<Vec<u8>> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hi = hex(*b.get(i + 1)?)?;
            let lo = hex(*b.get(i + 2)?)?;
            out.push(hi << 4 | lo);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    Some(out)
}

#[cfg(unix)]
fn bytes_to_path(bytes: Vec<u8>) -> PathBuf {
    use std::os::unix::ffi::OsStringExt;
    PathBuf::from(std::ffi::OsString::from_vec(bytes))
}

#[cfg(not(unix))]
fn bytes_to_path(bytes: Vec<u8>) -> PathBuf {
    PathBuf::from(String::from_utf8_lossy(&bytes).into_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(s: &str) -> Option<PathBuf> {
        parse_resource_location(s).unwrap()
    }

    #[test]
    fn variants() {
        let want = Some(PathBuf::from("/abs/path/resources"));
        assert_eq!(p("file:///abs/path/resources"), want);
        assert_eq!(p("file:///abs/path/resources/"), want);
        assert_eq!(p("file:/abs/path/resources"), want);
        assert_eq!(p("file:/abs/path/resources/"), want);
        assert_eq!(p("file://localhost/abs/path/resources/"), want);
        assert_eq!(p("FILE:///abs/path/resources"), want);
        assert_eq!(p("/abs/path/resources/"), want);
        assert_eq!(
            p("file:///tmp/my%20fmu/res%25ources/"),
            Some(PathBuf::from("/tmp/my fmu/res%ources"))
        );
        assert_eq!(p("file:///"), Some(PathBuf::from("/")));
        assert_eq!(p(""), None);
    }

    #[test]
    fn refusals() {
        assert!(matches!(
            parse_resource_location("http://example.org/r"),
            Err(LocationError::NotAFileUri(_))
        ));
        assert!(matches!(
            parse_resource_location("file://server/share"),
            Err(LocationError::RemoteHost(_))
        ));
        assert!(matches!(
            parse_resource_location("file:///a%2"),
            Err(LocationError::BadPercentEncoding(_))
        ));
        assert!(matches!(
            parse_resource_location("file:///a%zz"),
            Err(LocationError::BadPercentEncoding(_))
        ));
        assert!(matches!(
            parse_resource_location("relative/path"),
            Err(LocationError::NotAFileUri(_))
        ));
    }
}
