//! Typed errors of the library. Every error caused by user input names the file, the key
//! and what is allowed; the binary turns them into exit code 2 without a backtrace.

use std::path::PathBuf;

/// Errors raised while loading or validating input files and writing outputs.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("{file}: {action}: {source}")]
    Io {
        /// The file concerned.
        file: PathBuf,
        /// What was being done ("cannot read", "cannot write", …).
        action: &'static str,
        /// The underlying I/O error.
        source: std::io::Error,
    },
    /// A file is not valid TOML/CSV or does not match the expected schema
    /// (unknown key, wrong type, missing key). The message carries the line and the key.
    #[error("{file}: {message}")]
    Parse {
        /// The file concerned.
        file: PathBuf,
        /// The parser's description, including line and key where available.
        message: String,
    },
    /// A value parsed but is out of its allowed range.
    #[error("{file}: key `{key}`: {message}")]
    Invalid {
        /// The file concerned.
        file: PathBuf,
        /// Dotted path of the offending key, e.g. `link[2].mass_kg`.
        key: String,
        /// The value found and what is allowed.
        message: String,
    },
    /// A batch was stopped before its end (a caller cancelled its `BatchControl`):
    /// its finished rows are in the folders' `runs.partial.csv`, and a resumed batch completes it.
    #[error(
        "{file}: interrupted with {finished} runs finished (kept in runs.partial.csv); resume to complete the batch"
    )]
    Interrupted {
        /// The results folder.
        file: PathBuf,
        /// Runs finished in its folders (kept and new).
        finished: usize,
    },
}

/// Result type of the library.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// A `map_err` adapter for I/O on `file`: `.map_err(Error::io(path, "cannot read"))`.
    pub fn io<'a>(file: &'a std::path::Path, action: &'static str) -> impl FnOnce(std::io::Error) -> Error + 'a {
        move |source| Error::Io { file: file.to_path_buf(), action, source }
    }

    /// Shorthand for [`Error::Invalid`].
    pub fn invalid(file: impl Into<PathBuf>, key: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Invalid { file: file.into(), key: key.into(), message: message.into() }
    }
}

/// Reads a TOML file into a strict serde structure, mapping every failure to an [`Error`]
/// that names the file (and, through the TOML parser, the line and the key).
pub fn read_toml<T: serde::de::DeserializeOwned>(path: &std::path::Path) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        file: path.to_path_buf(),
        action: "cannot read",
        source,
    })?;
    parse_toml(path, &text)
}

/// Parses TOML text (already read from `path`) into a strict serde structure.
pub fn parse_toml<T: serde::de::DeserializeOwned>(path: &std::path::Path, text: &str) -> Result<T> {
    toml::from_str(text)
        .map_err(|e| Error::Parse { file: path.to_path_buf(), message: e.to_string().trim_end().to_string() })
}

/// A value of one section of a file out of its allowed range: the key within the section (e.g.
/// `reaction_time_s`) and the value found with what is allowed. Every spec section reports its
/// problems this way ([`Validate`]); the file's loader prefixes the section and names the file.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// Dotted key within the section.
    pub key: String,
    /// The value found and what is allowed.
    pub message: String,
}

impl Problem {
    /// A problem at `key`.
    pub fn new(key: impl Into<String>, message: impl Into<String>) -> Self {
        Problem { key: key.into(), message: message.into() }
    }

    /// This problem as an [`Error::Invalid`] of `file`, its key prefixed by `section`
    /// (`supervisor` + `reaction_time_s` = `supervisor.reaction_time_s`).
    pub fn in_section(self, file: &std::path::Path, section: &str) -> Error {
        let key = if section.is_empty() { self.key } else { format!("{section}.{}", self.key) };
        Error::invalid(file, key, self.message)
    }
}

/// A spec section that checks its own values: the one validation idiom of every section of an
/// experiment file.
pub trait Validate {
    /// The first value out of its allowed range, if any.
    fn validate(&self) -> std::result::Result<(), Problem>;
}

/// Checks shared by the sections' [`Validate`] implementations; each names the key and what is
/// allowed.
pub mod check {
    use super::Problem;

    /// `v` is a finite number > 0.
    pub fn positive(key: &str, v: f64) -> Result<(), Problem> {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(Problem::new(key, format!("is {v}, allowed: a finite value > 0")))
        }
    }

    /// `v` is a finite number ≥ 0.
    pub fn nonnegative(key: &str, v: f64) -> Result<(), Problem> {
        if v.is_finite() && v >= 0.0 {
            Ok(())
        } else {
            Err(Problem::new(key, format!("is {v}, allowed: a finite value >= 0")))
        }
    }

    /// `v` is a finite number in (0, `max`], with `unit` for the message.
    pub fn positive_at_most(key: &str, v: f64, max: f64, unit: &str) -> Result<(), Problem> {
        if v.is_finite() && v > 0.0 && v <= max {
            Ok(())
        } else {
            Err(Problem::new(key, format!("is {v}, allowed: 0 < {key} <= {max} {unit}")))
        }
    }

    /// `v` is a finite number in [0, `max`], with `unit` for the message.
    pub fn nonnegative_at_most(key: &str, v: f64, max: f64, unit: &str) -> Result<(), Problem> {
        if v.is_finite() && v >= 0.0 && v <= max {
            Ok(())
        } else {
            Err(Problem::new(key, format!("is {v}, allowed: 0 <= {key} <= {max} {unit}")))
        }
    }

    /// `v` is a finite number in [0, `hi`) (a share of a range or of a limit).
    pub fn fraction_below(key: &str, v: f64, hi: f64) -> Result<(), Problem> {
        if v.is_finite() && (0.0..hi).contains(&v) {
            Ok(())
        } else {
            Err(Problem::new(key, format!("is {v}, allowed: 0 <= {key} < {hi}")))
        }
    }

    /// `v` is at least `lo`.
    pub fn at_least(key: &str, v: usize, lo: usize) -> Result<(), Problem> {
        if v >= lo {
            Ok(())
        } else {
            Err(Problem::new(key, format!("is {v}, allowed: >= {lo}")))
        }
    }

    /// `v` lies in `lo..=hi`.
    pub fn within(key: &str, v: usize, lo: usize, hi: usize) -> Result<(), Problem> {
        if (lo..=hi).contains(&v) {
            Ok(())
        } else {
            Err(Problem::new(key, format!("is {v}, allowed: {lo}..={hi}")))
        }
    }
}
