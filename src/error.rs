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
