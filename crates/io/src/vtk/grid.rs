//! A grid as either VTK reader leaves it ([`Grid`]), and its conversion to the mesh model
//! ([`assemble`]: tets, surface triangles, regions from a cell array, orientation, validation).

use std::collections::BTreeMap;

use super::cells::{classify, CellClass};
use super::{Location, NamedArray, VtkErrorKind, VtkMesh};
use crate::mesh_read::{validate_logged, BoundaryFaces};
use mammasim_fe::mesh::Mesh;

/// A point, cell or field array as read.
#[derive(Debug, Clone)]
pub(super) struct Array {
    pub(super) name: String,
    pub(super) ncomp: usize,
    pub(super) values: Vec<f64>,
    /// Declared with an integer type.
    pub(super) integer: bool,
}

/// A grid as read from either format, before conversion to the mesh model.
#[derive(Debug, Default)]
pub(super) struct Grid {
    pub(super) points: Vec<[f64; 3]>,
    /// Concatenated cell point ids.
    pub(super) conn: Vec<i64>,
    /// Per cell, the range of its ids in `conn` (checked to lie inside `conn`).
    pub(super) ranges: Vec<(usize, usize)>,
    pub(super) types: Vec<i64>,
    /// Where the connectivity and the cell types were read, for cell errors.
    pub(super) conn_at: Option<Location>,
    pub(super) types_at: Option<Location>,
    pub(super) point_arrays: Vec<Array>,
    pub(super) cell_arrays: Vec<Array>,
    pub(super) field_arrays: Vec<Array>,
}

/// Cell ranges from offsets `offsets` into a connectivity of length `conn_len`: `leading_zero`
/// for the legacy 5.x layout (`n + 1` offsets starting at 0), else VTU (`n` end offsets).
pub(super) fn ranges_from_offsets(
    offsets: &[i64],
    conn_len: usize,
    leading_zero: bool,
    at: Location,
) -> Result<Vec<(usize, usize)>, VtkErrorKind> {
    let bad = |expected: &str, found: String| VtkErrorKind::Syntax {
        at,
        expected: expected.to_owned(),
        found,
    };
    let mut ranges = Vec::with_capacity(offsets.len());
    let (mut start, rest) = if leading_zero {
        match offsets.split_first() {
            None => (0usize, offsets),
            Some((&first, rest)) => {
                if first != 0 {
                    return Err(bad("offsets starting at 0", first.to_string()));
                }
                (0, rest)
            }
        }
    } else {
        (0, offsets)
    };
    for (i, &o) in rest.iter().enumerate() {
        let end = usize::try_from(o)
            .ok()
            .filter(|&e| e >= start && e <= conn_len)
            .ok_or_else(|| {
                bad(
                    &format!(
                        "offset {i} non-decreasing and within the connectivity \
                         (0..={conn_len}, previous {start})"
                    ),
                    o.to_string(),
                )
            })?;
        ranges.push((start, end));
        start = end;
    }
    if start != conn_len {
        return Err(VtkErrorKind::Count {
            at,
            what: "connectivity length (last offset)".into(),
            expected: start,
            found: conn_len,
        });
    }
    Ok(ranges)
}

/// Cell-array names that name regions, in order of preference (compared case-insensitively).
const REGION_NAMES: [&str; 5] = [
    "region",
    "material",
    "materialids",
    "gmsh:physical",
    "cellentityids",
];

/// Whether an array can hold region ids: one component, all values finite integers.
fn integer_valued(a: &Array) -> bool {
    a.ncomp == 1
        && a.values
            .iter()
            .all(|v| v.is_finite() && v.fract() == 0.0 && v.abs() <= 9.007_199_254_740_992e15)
}

/// Converts the grid to the mesh model (see the `vtk` module docs), then orients and validates.
pub(super) fn assemble(g: Grid) -> Result<VtkMesh, VtkErrorKind> {
    let n_points = g.points.len();
    let conn_at = g.conn_at.unwrap_or(Location { line: 0, byte: 0 });
    let types_at = g.types_at.unwrap_or(conn_at);
    if g.types.len() != g.ranges.len() {
        return Err(VtkErrorKind::Count {
            at: types_at,
            what: "cell types (one per cell)".into(),
            expected: g.ranges.len(),
            found: g.types.len(),
        });
    }
    let mut tets = Vec::new();
    let mut tet_cells = Vec::new();
    let mut triangles = Vec::new();
    let mut skipped: BTreeMap<u8, usize> = BTreeMap::new();
    for (cell, (&t, &(s, e))) in g.types.iter().zip(&g.ranges).enumerate() {
        let ids = g.conn.get(s..e).unwrap_or(&[]);
        let size_err = |expected: String| VtkErrorKind::CellSize {
            at: conn_at,
            cell,
            cell_type: t,
            expected,
            found: ids.len(),
        };
        let class = classify(t);
        match class {
            CellClass::Tet(n) | CellClass::Triangle(n) if ids.len() != n => {
                return Err(size_err(n.to_string()))
            }
            CellClass::Skip { min, exact } => {
                if exact && ids.len() != min {
                    return Err(size_err(min.to_string()));
                }
                if ids.len() < min {
                    return Err(size_err(format!("at least {min}")));
                }
            }
            CellClass::Volume(name) => {
                return Err(VtkErrorKind::UnsupportedCellType {
                    at: types_at,
                    cell,
                    cell_type: t,
                    name,
                })
            }
            CellClass::Unknown => {
                return Err(VtkErrorKind::UnknownCellType {
                    at: types_at,
                    cell,
                    cell_type: t,
                })
            }
            _ => {}
        }
        let mut idx = [0usize; 4];
        for (k, &id) in ids.iter().enumerate() {
            let v = usize::try_from(id).ok().filter(|&v| v < n_points).ok_or(
                VtkErrorKind::PointIdOutOfRange {
                    at: conn_at,
                    cell,
                    id,
                    n_points,
                },
            )?;
            if let Some(slot) = idx.get_mut(k) {
                *slot = v;
            }
        }
        match class {
            CellClass::Tet(_) => {
                tets.push(idx);
                tet_cells.push(cell);
            }
            CellClass::Triangle(_) => {
                triangles.push([idx[0], idx[1], idx[2]]);
                *skipped.entry(t as u8).or_default() += 1;
            }
            _ => *skipped.entry(t as u8).or_default() += 1,
        }
    }

    // Cell arrays restricted to the tets.
    let n_cells = g.ranges.len();
    let mut cell_arrays = Vec::with_capacity(g.cell_arrays.len());
    for a in g.cell_arrays {
        let nc = a.ncomp;
        if a.values.len() != n_cells * nc {
            // Guarded by the parsers; keep the invariant without panicking.
            continue;
        }
        let mut values = Vec::with_capacity(tet_cells.len() * nc);
        for &c in &tet_cells {
            values.extend_from_slice(a.values.get(c * nc..(c + 1) * nc).unwrap_or(&[]));
        }
        cell_arrays.push(Array { values, ..a });
    }

    // Regions.
    let chosen = REGION_NAMES
        .iter()
        .find_map(|want| {
            cell_arrays
                .iter()
                .position(|a| a.name.eq_ignore_ascii_case(want) && integer_valued(a))
        })
        .or_else(|| {
            cell_arrays
                .iter()
                .position(|a| a.integer && integer_valued(a))
        });
    let (regions, tet_region, region_array) = match chosen {
        Some(i) => {
            let a = &cell_arrays[i];
            let mut distinct: Vec<i64> = a.values.iter().map(|&v| v as i64).collect();
            distinct.sort_unstable();
            distinct.dedup();
            let tet_region = a
                .values
                .iter()
                .map(|&v| distinct.binary_search(&(v as i64)).unwrap_or(0))
                .collect();
            let regions = distinct.iter().map(|v| format!("region_{v}")).collect();
            (regions, tet_region, Some(a.name.clone()))
        }
        None => (vec!["tissue".to_owned()], vec![0; tets.len()], None),
    };

    let mut mesh = Mesh {
        nodes: g.points,
        tets,
        regions,
        tet_region,
        ..Default::default()
    };
    let reoriented_tets = mesh.fix_orientation();

    // Keep the triangles that are boundary faces.
    let dropped_triangles = if !triangles.is_empty() && !mesh.tets.is_empty() {
        let boundary = BoundaryFaces::of(&mesh);
        let before = triangles.len();
        triangles.retain(|&f| boundary.contains(f));
        before - triangles.len()
    } else {
        let n = triangles.len();
        triangles.clear();
        n
    };
    if dropped_triangles > 0 {
        tracing::warn!(
            "{dropped_triangles} triangles are not boundary faces of the tet mesh; \
             left out of the 'surface' facet set"
        );
    }
    if !triangles.is_empty() {
        mesh.facet_sets.insert("surface".to_owned(), triangles);
    }

    let warnings = validate_logged(&mesh)?;
    mesh.orient_facet_sets_outward();

    let out = |v: Vec<Array>| -> Vec<NamedArray> {
        v.into_iter().map(|a| (a.name, a.ncomp, a.values)).collect()
    };
    Ok(VtkMesh {
        mesh,
        point_data: out(g.point_arrays),
        cell_data: out(cell_arrays),
        field_data: out(g.field_arrays),
        region_array,
        skipped_cells: skipped,
        dropped_triangles,
        reoriented_tets,
        warnings,
    })
}
