//! What the readers share for reporting errors: positions in the input ([`Location`],
//! [`LineOrByte`]), short quotes of offending input (`show` and its variants), the file-path
//! prefix of messages, the "expected ..., found ..." error ([`SyntaxError`]), and the error of
//! a reader that picks its format by extension ([`FileError`]).

use std::fmt;
use std::path::{Path, PathBuf};

/// A position in the input: 1-based line and 0-based byte offset.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Location {
    pub line: usize,
    pub byte: usize,
}

impl Location {
    /// The location of byte `byte` of `input` (its line counted up to the input's end).
    pub fn of(input: &[u8], byte: usize) -> Location {
        Location {
            line: line_of(input, byte),
            byte,
        }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {} (byte {})", self.line, self.byte)
    }
}

/// The 1-based line of byte `byte` of `input` (clamped to its length).
pub(crate) fn line_of(input: &[u8], byte: usize) -> usize {
    let end = byte.min(input.len());
    1 + input[..end].iter().filter(|&&c| c == b'\n').count()
}

/// The newlines of an input, for many [`Location`]s without rescanning it.
pub(crate) struct LineIndex {
    newlines: Vec<usize>,
}

impl LineIndex {
    pub(crate) fn new(input: &[u8]) -> LineIndex {
        let newlines = input
            .iter()
            .enumerate()
            .filter(|(_, &c)| c == b'\n')
            .map(|(i, _)| i)
            .collect();
        LineIndex { newlines }
    }

    /// The location of byte `byte`, as [`Location::of`] gives it.
    pub(crate) fn location(&self, byte: usize) -> Location {
        let line = 1 + self.newlines.partition_point(|&n| n < byte);
        Location { line, byte }
    }
}

/// Where in the input a problem is: a 1-based line (text) or a 0-based byte offset (binary
/// data). The Gmsh reader calls it `Location`, the surface readers `Pos`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LineOrByte {
    /// 1-based line number (text).
    Line(usize),
    /// 0-based byte offset (binary data).
    Byte(usize),
}

impl fmt::Display for LineOrByte {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LineOrByte::Line(l) => write!(f, "line {l}"),
            LineOrByte::Byte(b) => write!(f, "byte offset {b}"),
        }
    }
}

/// How many characters of offending input a message quotes.
const EXCERPT_CHARS: usize = 40;

/// The first 40 characters of `s`, with `...` when there is more.
pub(crate) fn excerpt(s: &str) -> String {
    let mut out: String = s.chars().take(EXCERPT_CHARS).collect();
    if s.chars().nth(EXCERPT_CHARS).is_some() {
        out.push_str("...");
    }
    out
}

/// Offending input (text or bytes) for a message: its [`excerpt`] (invalid UTF-8 replaced) in
/// single quotes.
pub(crate) fn show(input: impl AsRef<[u8]>) -> String {
    format!("'{}'", excerpt(&String::from_utf8_lossy(input.as_ref())))
}

/// Offending input for a message, as the Gmsh and Abaqus readers quote it: at most 40 bytes,
/// escaped, in double quotes, with `...` when there is more.
pub(crate) fn show_escaped(bytes: &[u8]) -> String {
    let head = bytes.get(..EXCERPT_CHARS).unwrap_or(bytes);
    let mut out = format!("\"{}\"", String::from_utf8_lossy(head).escape_debug());
    if bytes.len() > head.len() {
        out.push_str("...");
    }
    out
}

/// `"path: "` when a path is known, else empty; for messages.
pub(crate) fn path_prefix(path: &Option<PathBuf>) -> String {
    match path {
        Some(p) => format!("{}: ", p.display()),
        None => String::new(),
    }
}

/// `"'path': "` when a path is known, else empty; for the Gmsh and Abaqus messages.
pub(crate) fn quoted_path_prefix(path: &Option<PathBuf>) -> String {
    match path {
        Some(p) => format!("'{}': ", p.display()),
        None => String::new(),
    }
}

/// Malformed input: where, what was expected and what was found.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{at}: expected {expected}, found {found}")]
pub struct SyntaxError {
    pub at: Location,
    pub expected: String,
    pub found: String,
}

impl SyntaxError {
    /// An error at byte `pos` of `input`.
    pub(crate) fn new(
        input: &[u8],
        pos: usize,
        expected: impl Into<String>,
        found: impl Into<String>,
    ) -> SyntaxError {
        SyntaxError {
            at: Location::of(input, pos),
            expected: expected.into(),
            found: found.into(),
        }
    }
}

/// Error of a reader of several formats: the file (when read from a path) and what went wrong
/// (`kind`, the reader's own error). [`crate::vtk::VtkError`], [`crate::surface::SurfaceError`]
/// and [`crate::trace::TraceError`] are this.
#[derive(Debug, thiserror::Error)]
#[error("{}{kind}", path_prefix(.path))]
pub struct FileError<K> {
    /// The file, when the input came from a path.
    pub path: Option<PathBuf>,
    pub kind: K,
}

impl<K> From<K> for FileError<K> {
    fn from(kind: K) -> Self {
        FileError { path: None, kind }
    }
}

impl<K> FileError<K> {
    /// `kind`, found in the file `path`.
    pub(crate) fn in_file(path: &Path, kind: K) -> Self {
        FileError {
            path: Some(path.to_owned()),
            kind,
        }
    }
}

/// The lower-cased extension of `path`, empty when it has none.
pub(crate) fn extension(path: &Path) -> String {
    path.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default()
}

/// A reader of one format from the bytes of a file, for [`read_by_extension`].
pub(crate) type Reader<T, K> = fn(&[u8]) -> Result<T, FileError<K>>;

/// Reads `path` with the reader that `readers` lists for its lower-cased extension; the error
/// `unknown(extension)` when none is listed, `io(error)` when the file cannot be read. Errors
/// carry the path.
pub(crate) fn read_by_extension<T, K>(
    path: &Path,
    readers: &[(&str, Reader<T, K>)],
    unknown: impl FnOnce(String) -> K,
    io: impl FnOnce(std::io::Error) -> K,
) -> Result<T, FileError<K>> {
    let ext = extension(path);
    let Some(&(_, read)) = readers.iter().find(|(e, _)| *e == ext) else {
        return Err(FileError::in_file(path, unknown(ext)));
    };
    let bytes = std::fs::read(path).map_err(|e| FileError::in_file(path, io(e)))?;
    read(&bytes).map_err(|e| FileError::in_file(path, e.kind))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn excerpts_are_cut_at_40_characters() {
        let long = "é".repeat(41);
        assert_eq!(excerpt(&long[..80]), "é".repeat(40));
        assert_eq!(excerpt(&long), format!("{}...", "é".repeat(40)));
        assert_eq!(show(b"ab\xff"), "'ab\u{fffd}'");
        assert_eq!(show_escaped(b"a\"b"), "\"a\\\"b\"");
        assert_eq!(
            show_escaped(&[b'x'; 41]),
            format!("\"{}\"...", "x".repeat(40))
        );
    }

    #[test]
    fn line_index_agrees_with_location_of() {
        let input = b"a\nbc\n\nd";
        let index = LineIndex::new(input);
        for byte in 0..=input.len() + 2 {
            assert_eq!(index.location(byte), Location::of(input, byte), "{byte}");
        }
    }
}
