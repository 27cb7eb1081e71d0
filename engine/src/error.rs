//! The one error type every asset loader returns.

use std::fmt;
use std::path::{Path, PathBuf};

/// Why an asset could not be loaded.
///
/// Every variant carries the file it is about, and `Display` starts with that
/// path (plus `:line` when the line is known), so a message can be printed as
/// is: `models/x.obj:12: face index 0 is invalid`.
#[derive(Debug, thiserror::Error)]
pub enum AssetError {
    /// The file could not be opened or read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file that failed.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// The file was read but its text is malformed.
    #[error("{}{}: {message}", path.display(), LineSuffix(*line))]
    Parse {
        /// The file that failed.
        path: PathBuf,
        /// 1-based line of the first problem, where it could be located.
        line: Option<usize>,
        /// What is wrong with that line.
        message: String,
    },
    /// An image file could not be decoded.
    #[error("{}: {message}", path.display())]
    Image {
        /// The file that failed.
        path: PathBuf,
        /// What the decoder said.
        message: String,
    },
    /// The file parsed but holds nothing drawable (no triangles, e.g. only
    /// points or lines).
    #[error("{}: no triangles to draw (the file has only points, lines or nothing)", path.display())]
    Empty {
        /// The file that failed.
        path: PathBuf,
    },
}

impl AssetError {
    /// The file this error is about.
    pub fn path(&self) -> &Path {
        match self {
            AssetError::Io { path, .. }
            | AssetError::Parse { path, .. }
            | AssetError::Image { path, .. }
            | AssetError::Empty { path } => path,
        }
    }

    /// Shorthand for a [`AssetError::Parse`] at a known or unknown line.
    pub fn parse(path: &Path, line: Option<usize>, message: impl Into<String>) -> Self {
        AssetError::Parse { path: path.to_path_buf(), line, message: message.into() }
    }
}

/// Formats `:line` only when the line is known.
struct LineSuffix(Option<usize>);

impl fmt::Display for LineSuffix {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(line) => write!(f, ":{line}"),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_error_display_starts_with_path_and_line() {
        let e = AssetError::parse(Path::new("models/x.obj"), Some(12), "face index 0 out of range");
        assert_eq!(e.to_string(), "models/x.obj:12: face index 0 out of range");
    }

    #[test]
    fn parse_error_without_line_has_no_line_suffix() {
        let e = AssetError::parse(Path::new("x.obj"), None, "bad");
        assert_eq!(e.to_string(), "x.obj: bad");
    }

    #[test]
    fn every_variant_display_starts_with_path() {
        let p = PathBuf::from("dir/asset.bin");
        let errors = [
            AssetError::Io {
                path: p.clone(),
                source: std::io::Error::new(std::io::ErrorKind::NotFound, "gone"),
            },
            AssetError::Image { path: p.clone(), message: "bad png".into() },
            AssetError::Empty { path: p.clone() },
        ];
        for e in errors {
            assert!(e.to_string().starts_with("dir/asset.bin: "), "{e}");
            assert_eq!(e.path(), p.as_path());
        }
    }
}
