//! Parsing of `fmuResourceLocation` (an URI, RFC 3986) into a directory.

use std::path::PathBuf;

fn percent_decode(s: &str) -> Result<String, String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut k = 0;
    while k < bytes.len() {
        if bytes[k] == b'%' {
            let hex = s
                .get(k + 1..k + 3)
                .ok_or_else(|| format!("bad percent escape at position {k}"))?;
            out.push(u8::from_str_radix(hex, 16).map_err(|_| format!("bad percent escape %{hex}"))?);
            k += 3;
        } else {
            out.push(bytes[k]);
            k += 1;
        }
    }
    String::from_utf8(out).map_err(|_| "percent escapes do not decode to UTF-8".to_string())
}

/// The local directory a `file:` URI names. Accepts `file:///p`, `file://localhost/p`, `file:/p`
/// (all seen from importers) with percent-encoding; refuses empty strings, other schemes and
/// remote hosts.
pub fn resource_directory(uri: &str) -> Result<PathBuf, String> {
    if uri.is_empty() {
        return Err("the resource location is empty".into());
    }
    let rest = uri
        .strip_prefix("file:")
        .or_else(|| uri.strip_prefix("FILE:"))
        .ok_or_else(|| format!("the resource location \"{uri}\" is not a file: URI"))?;
    let path = if let Some(authority_and_path) = rest.strip_prefix("//") {
        let (host, path) = match authority_and_path.find('/') {
            Some(k) => authority_and_path.split_at(k),
            None => (authority_and_path, ""),
        };
        if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
            return Err(format!(
                "the resource location \"{uri}\" names the remote host \"{host}\""
            ));
        }
        path
    } else {
        rest
    };
    if !path.starts_with('/') {
        return Err(format!("the resource location \"{uri}\" has no absolute path"));
    }
    let decoded = percent_decode(path).map_err(|e| format!("the resource location \"{uri}\": {e}"))?;
    // A Windows drive path arrives as /C:/...; keep it usable there.
    #[cfg(windows)]
    let decoded = if decoded.as_bytes().get(2) == Some(&b':') {
        decoded[1..].to_string()
    } else {
        decoded
    };
    Ok(PathBuf::from(decoded))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accepts_the_forms_importers_use() {
        for uri in [
            "file:///tmp/a%20b/resources",
            "file://localhost/tmp/a%20b/resources",
            "file:/tmp/a%20b/resources",
        ] {
            assert_eq!(
                resource_directory(uri).unwrap(),
                PathBuf::from("/tmp/a b/resources"),
                "{uri}"
            );
        }
    }

    #[test]
    fn refuses_odd_forms() {
        for uri in [
            "",
            "http://x/y",
            "file://server/share",
            "file:relative",
            "file:///bad%zz",
        ] {
            assert!(resource_directory(uri).is_err(), "{uri}");
        }
    }
}
