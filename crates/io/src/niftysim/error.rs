//! The error of the NiftySim reader and of the conversion to a mesh.

use std::path::PathBuf;

use crate::diagnostics::{Location, SyntaxError};
use mammasim_fe::mesh::MeshError;

/// Error reading a NiftySim model or converting it to a mesh. `element` is the path of the
/// offending XML element from the root (e.g. `Model/ElementSet[2]/Material`).
#[derive(Debug, thiserror::Error)]
pub enum NiftySimError {
    #[error("cannot read NiftySim model '{}': {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// An error in the file `path` (from [`read_niftysim_file`](super::read_niftysim_file)).
    #[error("'{}': {source}", path.display())]
    InFile {
        path: PathBuf,
        #[source]
        source: Box<NiftySimError>,
    },
    /// Not well-formed XML.
    #[error("malformed XML: {0}")]
    Xml(#[source] SyntaxError),
    #[error("{at}: expected the root element <Model>, found {found}")]
    NotAModel { at: Location, found: String },
    #[error("{at}: {element}: missing child element <{child}>")]
    MissingElement {
        at: Location,
        element: String,
        child: &'static str,
    },
    #[error("{at}: {element}: missing attribute {attribute}")]
    MissingAttribute {
        at: Location,
        element: String,
        attribute: &'static str,
    },
    #[error("{at}: {element}: attribute {attribute}=\"{value}\": expected {expected}")]
    BadAttribute {
        at: Location,
        element: String,
        attribute: &'static str,
        value: String,
        expected: String,
    },
    /// A token of an element's text that is not the number expected (`index` is its 0-based
    /// position in the text).
    #[error("{at}: {element}: value {index}: expected {expected}, found '{found}'")]
    BadNumber {
        at: Location,
        element: String,
        index: usize,
        expected: &'static str,
        found: String,
    },
    /// A list whose length disagrees with its count attribute (or with the fixed length of
    /// a vector or scalar).
    #[error("{at}: {element}: {what}: expected {expected}, found {found}")]
    Count {
        at: Location,
        element: String,
        what: String,
        expected: usize,
        found: usize,
    },
    /// A node or element index past the end (`index` is the position of the value in the
    /// element's text).
    #[error(
        "{at}: {element}: value {index}: {kind} index {value} is out of range \
         (the model has {limit} {kind}s)"
    )]
    IndexOutOfRange {
        at: Location,
        element: String,
        index: usize,
        kind: &'static str,
        value: usize,
        limit: usize,
    },
    #[error(
        "{at}: Model/Elements: element type '{element_type}' is not supported \
         (only the linear tetrahedra T4 and T4ANP)"
    )]
    UnsupportedElementType { at: Location, element_type: String },
    /// A valid NiftySim feature this reader does not handle.
    #[error("{at}: {element}: {what} is not supported")]
    Unsupported {
        at: Location,
        element: String,
        what: String,
    },
    /// A value that parsed but makes no sense (a zero direction, a wrong parameter count).
    #[error("{at}: {element}: expected {expected}, found {found}")]
    BadValue {
        at: Location,
        element: String,
        expected: String,
        found: String,
    },
    #[error("{at}: {element}: the corners a, b, c are collinear and do not span a plate")]
    DegeneratePlate { at: Location, element: String },
    #[error("element set {set} lists element {element}, but the model has {n_elements} elements")]
    ElementOutOfRange {
        set: usize,
        element: usize,
        n_elements: usize,
    },
    #[error("element {element} is in element sets {first} and {second}")]
    ElementInTwoSets {
        element: usize,
        first: usize,
        second: usize,
    },
    #[error("element {element} is in no element set (so it has no material)")]
    ElementInNoSet { element: usize },
    /// The model was read but its mesh failed [`Mesh::validate`](mammasim_fe::mesh::Mesh::validate).
    #[error("invalid mesh: {0}")]
    Invalid(#[from] MeshError),
}
