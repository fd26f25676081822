//! The native JSON mesh format.
//!
//! ```json
//! {
//!   "nodes": [[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], ...],
//!   "tets": [[0, 1, 2, 3], ...],
//!   "regions": ["breast", "chestwall"],
//!   "tet_region": [0, 1, ...],
//!   "node_sets": {"posterior": [0, 4, 7], "nipple_left": [42]},
//!   "facet_sets": {"skin": [[0, 2, 1], ...]},
//!   "landmarks": {"sternal_notch": [0.0, 120.0, 35.0]}
//! }
//! ```
//!
//! Coordinates are in mm, indices 0-based. `regions` defaults to `["tissue"]`; `tet_region` may
//! be omitted only when there is exactly one region (every tet then belongs to it).
//! `node_sets`, `facet_sets` and `landmarks` default to empty. Unknown keys are ignored.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::mesh_read::validate_logged;
use mammasim_fe::mesh::{Mesh, MeshError};

/// Error reading a JSON mesh.
#[derive(Debug, thiserror::Error)]
pub enum JsonMeshError {
    /// Malformed JSON or a value of the wrong shape/type.
    #[error("JSON mesh parse error at line {line}, column {column}: {message}")]
    Parse {
        line: usize,
        column: usize,
        message: String,
    },
    #[error("cannot read mesh file '{}': {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("mesh has {regions} regions but no \"tet_region\" array")]
    MissingTetRegion { regions: usize },
    /// The document parsed but the mesh failed [`Mesh::validate`].
    #[error("invalid mesh: {0}")]
    Invalid(#[from] MeshError),
}

impl From<serde_json::Error> for JsonMeshError {
    fn from(e: serde_json::Error) -> Self {
        let full = e.to_string();
        // serde_json appends " at line L column C"; keep the position in the fields only.
        let suffix = format!(" at line {} column {}", e.line(), e.column());
        let message = full.strip_suffix(&suffix).unwrap_or(&full).to_owned();
        JsonMeshError::Parse {
            line: e.line(),
            column: e.column(),
            message,
        }
    }
}

/// A volume mesh in mammasim's native JSON: coordinates in mm, indices 0-based, tets
/// positively oriented or not (they are reoriented). Unknown keys are ignored.
#[derive(Deserialize, schemars::JsonSchema)]
pub struct NativeMesh {
    /// Node coordinates `[x, y, z]`, mm.
    pub nodes: Vec<[f64; 3]>,
    /// Tetrahedra as four node indices.
    pub tets: Vec<[usize; 4]>,
    /// Region names (default `["tissue"]`).
    #[serde(default)]
    pub regions: Option<Vec<String>>,
    /// The region index of each tet; may be left out when there is one region.
    #[serde(default)]
    pub tet_region: Option<Vec<usize>>,
    /// Named node sets (a one-node set doubles as a landmark).
    #[serde(default)]
    pub node_sets: BTreeMap<String, Vec<usize>>,
    /// Named sets of boundary faces, as node triples.
    #[serde(default)]
    pub facet_sets: BTreeMap<String, Vec<[usize; 3]>>,
    /// Named points, mm, that need not be nodes.
    #[serde(default)]
    pub landmarks: BTreeMap<String, [f64; 3]>,
}

/// Parses and validates a JSON mesh. On success the facet sets are reoriented outward
/// ([`Mesh::orient_facet_sets_outward`]); validation warnings are logged with `tracing`.
pub fn read_json_mesh(text: &str) -> Result<Mesh, JsonMeshError> {
    let dto: NativeMesh = serde_json::from_str(text)?;
    let regions = dto.regions.unwrap_or_else(|| vec!["tissue".to_owned()]);
    let tet_region = match dto.tet_region {
        Some(tr) => tr,
        None if regions.len() == 1 => vec![0; dto.tets.len()],
        None => {
            return Err(JsonMeshError::MissingTetRegion {
                regions: regions.len(),
            })
        }
    };
    let mut mesh = Mesh {
        nodes: dto.nodes,
        tets: dto.tets,
        regions,
        tet_region,
        node_sets: dto.node_sets,
        facet_sets: dto.facet_sets,
        landmarks: dto.landmarks,
    };
    validate_logged(&mesh)?;
    mesh.orient_facet_sets_outward();
    Ok(mesh)
}

/// Reads a file and parses it with [`read_json_mesh`].
pub fn read_json_mesh_file(path: &Path) -> Result<Mesh, JsonMeshError> {
    let text = std::fs::read_to_string(path).map_err(|source| JsonMeshError::Io {
        path: path.to_owned(),
        source,
    })?;
    read_json_mesh(&text)
}

/// A JSON number: Rust's shortest round-trip representation, `null` for NaN/infinity (which
/// JSON cannot represent; such a file is rejected on reading).
fn push_f64(out: &mut String, v: f64) {
    if v.is_finite() {
        let _ = write!(out, "{v:?}");
    } else {
        out.push_str("null");
    }
}

fn push_str(out: &mut String, s: &str) {
    out.push_str(&serde_json::Value::String(s.to_owned()).to_string());
}

fn push_point(out: &mut String, p: &[f64; 3]) {
    out.push('[');
    for (i, v) in p.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        push_f64(out, *v);
    }
    out.push(']');
}

fn push_ids(out: &mut String, ids: &[usize]) {
    out.push('[');
    for (i, v) in ids.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        let _ = write!(out, "{v}");
    }
    out.push(']');
}

/// Writes `items` as a JSON array with one item per line at the given indent.
fn push_rows<T>(
    out: &mut String,
    items: &[T],
    indent: &str,
    mut item: impl FnMut(&mut String, &T),
) {
    if items.is_empty() {
        out.push_str("[]");
        return;
    }
    out.push_str("[\n");
    for (i, it) in items.iter().enumerate() {
        out.push_str(indent);
        out.push_str("  ");
        item(out, it);
        if i + 1 < items.len() {
            out.push(',');
        }
        out.push('\n');
    }
    out.push_str(indent);
    out.push(']');
}

/// Writes a JSON object `{ "name": <value>, ... }`, one entry per line.
fn push_map<T>(
    out: &mut String,
    map: &BTreeMap<String, T>,
    mut value: impl FnMut(&mut String, &T),
) {
    if map.is_empty() {
        out.push_str("{}");
        return;
    }
    out.push_str("{\n");
    for (i, (k, v)) in map.iter().enumerate() {
        out.push_str("    ");
        push_str(out, k);
        out.push_str(": ");
        value(out, v);
        if i + 1 < map.len() {
            out.push(',');
        }
        out.push('\n');
    }
    out.push_str("  }");
}

/// Serializes `mesh` in the native format, one node / tet / facet per line. Floats are written
/// in shortest round-trip form, so `read_json_mesh(&write_json_mesh(m))` reproduces a valid
/// mesh with outward facet sets; coordinates come back bit-exact only if serde_json's
/// `float_roundtrip` feature is enabled (otherwise its parser may be off by 1 ulp).
pub fn write_json_mesh(mesh: &Mesh) -> String {
    let mut out = String::with_capacity(64 * (mesh.nodes.len() + mesh.tets.len()) + 256);
    out.push_str("{\n  \"nodes\": ");
    push_rows(&mut out, &mesh.nodes, "  ", push_point);
    out.push_str(",\n  \"tets\": ");
    push_rows(&mut out, &mesh.tets, "  ", |o, t| push_ids(o, t));
    out.push_str(",\n  \"regions\": [");
    for (i, r) in mesh.regions.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        push_str(&mut out, r);
    }
    out.push_str("],\n  \"tet_region\": ");
    push_ids(&mut out, &mesh.tet_region);
    out.push_str(",\n  \"node_sets\": ");
    push_map(&mut out, &mesh.node_sets, |o, s| push_ids(o, s));
    out.push_str(",\n  \"facet_sets\": ");
    push_map(&mut out, &mesh.facet_sets, |o, s| {
        push_rows(o, s, "    ", |o, f| push_ids(o, f))
    });
    out.push_str(",\n  \"landmarks\": ");
    push_map(&mut out, &mesh.landmarks, push_point);
    out.push_str("\n}\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Unit cube split into 6 positively oriented Kuhn tets; bottom (z = 0) skin triangles
    /// given inward so that reading reorients them.
    const CUBE: &str = r#"{
        "nodes": [[0,0,0],[1,0,0],[0,1,0],[1,1,0],[0,0,1],[1,0,1],[0,1,1],[1,1,1]],
        "tets": [[0,1,3,7],[0,2,6,7],[0,4,5,7],[0,1,7,5],[0,4,7,6],[0,2,7,3]],
        "regions": ["breast", "chestwall"],
        "tet_region": [0,0,0,1,1,1],
        "node_sets": {"posterior": [0,1,2,3], "nipple_left": [7]},
        "facet_sets": {"bottom": [[0,1,3],[0,3,2]]},
        "landmarks": {"centre": [0.5, 0.5, 0.5]}
    }"#;

    #[test]
    fn reads_cube() {
        let m = read_json_mesh(CUBE).expect("valid");
        assert_eq!(m.n_nodes(), 8);
        assert_eq!(m.n_tets(), 6);
        assert!((m.volume() - 1.0).abs() < 1e-12);
        assert!((m.region_volume("chestwall") - 0.5).abs() < 1e-12);
        assert_eq!(m.node_set("posterior").unwrap(), &[0, 1, 2, 3]);
        assert_eq!(m.landmark("nipple_left"), Some([1.0, 1.0, 1.0]));
        assert_eq!(m.landmark("centre"), Some([0.5, 0.5, 0.5]));
        // Reoriented outward (normal -z): [0,3,1], [0,2,3].
        assert_eq!(m.facet_set("bottom").unwrap(), &[[0, 3, 1], [0, 2, 3]]);
        assert!((m.surface_area(m.facet_set("bottom").unwrap()) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn round_trip() {
        let mut m = read_json_mesh(CUBE).expect("valid");
        m.nodes[3] = [1.0 + f64::EPSILON, 1.0 - f64::EPSILON / 2.0, 1e-300];
        m.landmarks
            .insert("odd \"name\"\n".into(), [-1.5e-7, 3.0e12, 0.0]);
        let text = write_json_mesh(&m);
        // The writer emits shortest round-trip decimals ...
        assert!(text.contains("[1.0000000000000002, 0.9999999999999999, 1e-300]"));
        assert_eq!(
            "0.9999999999999999".parse::<f64>(),
            Ok(1.0 - f64::EPSILON / 2.0)
        );
        assert!(text.contains("\"tets\": [\n    [0, 1, 3, 7],\n"));
        // ... but serde_json without its `float_roundtrip` feature may parse them 1 ulp off.
        let mut back = read_json_mesh(&text).expect("round trip");
        for (a, b) in back.nodes.iter().zip(&m.nodes) {
            for (x, y) in a.iter().zip(b) {
                assert!((x - y).abs() <= f64::EPSILON * y.abs(), "{x} vs {y}");
            }
        }
        back.nodes.clone_from(&m.nodes);
        assert_eq!(back, m);
    }

    #[test]
    fn defaults() {
        let m =
            read_json_mesh(r#"{"nodes": [[0,0,0],[1,0,0],[0,1,0],[0,0,1]], "tets": [[0,1,2,3]]}"#)
                .expect("valid");
        assert_eq!(m.regions, vec!["tissue".to_owned()]);
        assert_eq!(m.tet_region, vec![0]);
        assert!(m.node_sets.is_empty() && m.facet_sets.is_empty() && m.landmarks.is_empty());
        let back = read_json_mesh(&write_json_mesh(&m)).expect("round trip");
        assert_eq!(back, m);
    }

    #[test]
    fn missing_tet_region() {
        let err = read_json_mesh(
            r#"{"nodes": [[0,0,0],[1,0,0],[0,1,0],[0,0,1]], "tets": [[0,1,2,3]],
                "regions": ["a", "b"]}"#,
        )
        .unwrap_err();
        assert!(matches!(
            err,
            JsonMeshError::MissingTetRegion { regions: 2 }
        ));
    }

    #[test]
    fn parse_error_has_position() {
        let text = "{\n  \"nodes\": [[0, 0, 0], [1, 0]],\n  \"tets\": []\n}";
        match read_json_mesh(text) {
            Err(JsonMeshError::Parse {
                line,
                column,
                message,
            }) => {
                assert_eq!(line, 2);
                assert!(column > 0);
                assert!(!message.contains("at line"), "{message}");
                assert!(message.contains("length 3"), "{message}");
            }
            other => panic!("unexpected {other:?}"),
        }
        let err = read_json_mesh("{\"nodes\": [], \"tets\": [[0, 1, -2, 3]]}").unwrap_err();
        assert!(err
            .to_string()
            .starts_with("JSON mesh parse error at line 1, column "));
        assert!(matches!(
            read_json_mesh("{\"tets\": []}"),
            Err(JsonMeshError::Parse { .. })
        ));
    }

    #[test]
    fn validation_error_is_wrapped() {
        // Tet 1 inverted.
        let text = CUBE.replace("[0,2,6,7]", "[0,2,7,6]");
        let err = read_json_mesh(&text).unwrap_err();
        match &err {
            JsonMeshError::Invalid(MeshError::InvertedTet { tets, count }) => {
                assert_eq!((tets.as_slice(), *count), (&[1usize][..], 1));
            }
            other => panic!("unexpected {other:?}"),
        }
        assert_eq!(
            err.to_string(),
            "invalid mesh: 1 inverted tet (negative volume), first: [1]"
        );
        let err = read_json_mesh(&CUBE.replace("[0,0,0,1,1,1]", "[0,0,0,0,0,0]")).unwrap_err();
        assert!(matches!(
            err,
            JsonMeshError::Invalid(MeshError::EmptyRegion { .. })
        ));
    }

    #[test]
    fn io_error_names_path() {
        let path = Path::new("/nonexistent/dir/mesh.json");
        let err = read_json_mesh_file(path).unwrap_err();
        match &err {
            JsonMeshError::Io { path: p, .. } => assert_eq!(p, path),
            other => panic!("unexpected {other:?}"),
        }
        assert!(err.to_string().contains("/nonexistent/dir/mesh.json"));
    }

    #[test]
    fn reads_file() {
        let path =
            std::env::temp_dir().join(format!("mammasim_json_mesh_{}.json", std::process::id()));
        std::fs::write(&path, CUBE).expect("write temp file");
        let m = read_json_mesh_file(&path);
        let _ = std::fs::remove_file(&path);
        assert_eq!(m.expect("valid").n_tets(), 6);
    }
}
