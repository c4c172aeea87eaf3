//! wfiris' configuration files — camera files, recognition settings, design files — are TOML read into typed
//! settings with [`from_toml`]; and the [`budget`] of memory one request may use, checked before large
//! allocations ([`check_memory`]); user files are read only when regular and not too large ([`files`]). A file that does not parse gives one [`ConfigError`] line: where (the origin, the
//! line and, when the error points at a key, `table.key`) and why.
//!
//! ```
//! #[derive(serde::Deserialize, Debug)]
//! #[serde(deny_unknown_fields)]
//! struct Matching { threshold: f64 }
//! #[derive(serde::Deserialize, Debug)]
//! #[serde(deny_unknown_fields)]
//! struct Settings { matching: Matching }
//!
//! let ok: Settings = wfiris_config::from_toml("[matching]\nthreshold = 0.3\n", "a.toml").unwrap();
//! assert_eq!(ok.matching.threshold, 0.3);
//! let e = wfiris_config::from_toml::<Settings>("[matching]\nthreshold = \"high\"\n", "a.toml").unwrap_err();
//! assert!(e.to_string().starts_with("a.toml: line 2 (matching.threshold): "), "{e}");
//! ```

pub mod budget;
pub mod files;

pub use budget::{check_memory, BudgetError};
pub use files::{read_regular_file, read_settings_file};

use serde::de::DeserializeOwned;

/// A configuration file that could not be read as its settings.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{origin}: {reason}")]
pub struct ConfigError {
    /// The file (or what stands for it), with the line and the field when known.
    pub origin: String,
    pub reason: String,
}

/// Parses `text` as `T`; `origin` (a path, say) starts every error message.
pub fn from_toml<T: DeserializeOwned>(text: &str, origin: &str) -> Result<T, ConfigError> {
    toml::from_str(text).map_err(|e| locate(text, origin, &e))
}

/// A TOML error as one line: `origin: line N (table.key): reason`.
pub fn locate(text: &str, origin: &str, e: &toml::de::Error) -> ConfigError {
    let reason = e.message().replace('\n', " ");
    let Some(span) = e.span() else {
        return ConfigError {
            origin: origin.to_string(),
            reason,
        };
    };
    let start = span.start.min(text.len());
    let before = &text[..start];
    let line = before.matches('\n').count() + 1;
    // The table the error is in (the last [header] above it) and the key on its line, when it has one.
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let line_text = text[line_start..].lines().next().unwrap_or("");
    let key = line_text
        .split_once('=')
        .map(|(k, _)| k.trim().trim_matches('"'))
        .filter(|k| !k.is_empty() && !k.starts_with('['));
    let table = before[..line_start]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('[') && !l.starts_with("[["))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim().to_string());
    let field = match (table, key) {
        (Some(t), Some(k)) => format!(" ({t}.{k})"),
        (None, Some(k)) => format!(" ({k})"),
        _ => String::new(),
    };
    ConfigError {
        origin: format!("{origin}: line {line}{field}"),
        reason,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Deserialize, Debug)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Inner {
        a: f64,
    }

    #[derive(serde::Deserialize, Debug)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Outer {
        name: String,
        inner: Inner,
    }

    #[test]
    fn errors_name_the_line_and_the_field() {
        let e = from_toml::<Outer>("name = 3\n[inner]\na = 1.0\n", "f.toml").unwrap_err();
        assert!(e.origin.starts_with("f.toml: line 1 (name)"), "{e}");
        let e =
            from_toml::<Outer>("name = \"x\"\n\n[inner]\na = 1.0\nb = 2\n", "f.toml").unwrap_err();
        assert!(e.origin.starts_with("f.toml: line 5 (inner.b)"), "{e}");
        assert!(
            e.reason.contains('b') && !e.to_string().contains('\n'),
            "{e}"
        );
        // Broken syntax still gives a line.
        let e = from_toml::<Outer>("name = \"x\n", "f.toml").unwrap_err();
        assert!(e.origin.starts_with("f.toml: line 1"), "{e}");
    }
}

/// Serde helpers for fixed-length values in settings files: exactly two numbers, not two and whatever follows
/// (serde's tuples take the first two elements of a longer TOML array and drop the rest).
pub mod exact {
    use serde::de::{Deserialize, Deserializer, Error};

    /// A `(low, high)` pair from an array of exactly two values.
    pub fn pair<'de, D: Deserializer<'de>, T: Deserialize<'de>>(d: D) -> Result<(T, T), D::Error> {
        let [a, b] = array2(d)?;
        Ok((a, b))
    }

    /// A `[T; 2]` from an array of exactly two values.
    pub fn array2<'de, D: Deserializer<'de>, T: Deserialize<'de>>(
        d: D,
    ) -> Result<[T; 2], D::Error> {
        let v: Vec<T> = Vec::deserialize(d)?;
        let n = v.len();
        <[T; 2]>::try_from(v).map_err(|_| D::Error::invalid_length(n, &"exactly two values"))
    }

    #[cfg(test)]
    mod tests {
        #[derive(serde::Deserialize, Debug)]
        struct Range {
            #[serde(deserialize_with = "super::pair")]
            r: (f32, f32),
        }

        #[test]
        fn two_values_and_no_more() {
            let ok: Range = crate::from_toml("r = [0.1, 0.5]", "t").unwrap();
            assert_eq!(ok.r, (0.1, 0.5));
            for bad in ["r = [0.1, 0.5, 0.9]", "r = [0.1]", "r = []"] {
                let e = crate::from_toml::<Range>(bad, "t").unwrap_err().to_string();
                assert!(e.contains("exactly two values"), "{bad}: {e}");
            }
            assert!(crate::from_toml::<Range>("r = [0.1, 0.5, \"junk\"]", "t").is_err());
        }
    }
}
