//! The view surface: a compact binary of a result's boundary for the browser's 3D view
//! (`GET /v1/jobs/{id}/mesh?format=view`). It carries the surface only, not the volume, and
//! maps straight onto typed arrays, so a 100k-tet result opens without parsing numbers.
//!
//! Layout, little-endian, every array aligned to 4 bytes:
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `MSVIEW01` |
//! | 4 | `u32` length `h` of the header |
//! | h | UTF-8 JSON header: `{"vertices": n, "triangles": m, "fields": [{"name", "label", "unit"}...]}` |
//! | 0..3 | spaces padding the header to a multiple of 4 |
//! | 12 n | `f32` reference positions, mm, `x y z` per vertex |
//! | 12 n | `f32` displacement, mm |
//! | 12 m | `u32` vertex indices, outward (right-hand) orientation |
//! | 4 n | per field: `f32` value per vertex, in the header's order |

use serde::{Deserialize, Serialize};

/// The first eight bytes of a view surface.
pub const MAGIC: &[u8; 8] = b"MSVIEW01";

/// A scalar per vertex that the view can colour by.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ViewField {
    /// Machine name, as in the VTU (`von_mises_kpa`).
    pub name: String,
    /// What a colour bar says (`von Mises stress`).
    pub label: String,
    /// Unit for the colour bar (`kPa`).
    pub unit: String,
    #[serde(skip)]
    pub values: Vec<f64>,
}

/// A triangulated surface in its reference place, its displacement and nodal fields.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ViewSurface {
    pub reference: Vec<[f64; 3]>,
    pub displacement: Vec<[f64; 3]>,
    pub triangles: Vec<[usize; 3]>,
    pub fields: Vec<ViewField>,
}

#[derive(Serialize, Deserialize)]
struct Header {
    vertices: usize,
    triangles: usize,
    fields: Vec<ViewField>,
}

#[derive(Debug, thiserror::Error)]
pub enum ViewError {
    #[error("not a view surface (no MSVIEW01 magic)")]
    Magic,
    #[error("view surface truncated: {0}")]
    Truncated(&'static str),
    #[error("view surface header: {0}")]
    Header(String),
    #[error("triangle {0} names vertex {1} of {2}")]
    Index(usize, u32, usize),
}

impl ViewSurface {
    /// The binary encoding (module docs).
    pub fn encode(&self) -> Vec<u8> {
        let n = self.reference.len();
        let header = Header {
            vertices: n,
            triangles: self.triangles.len(),
            fields: self.fields.clone(),
        };
        let mut json = serde_json::to_vec(&header).unwrap_or_default();
        while !json.len().is_multiple_of(4) {
            json.push(b' ');
        }
        let body = 4 * (6 * n + 3 * self.triangles.len() + self.fields.len() * n);
        let mut out = Vec::with_capacity(12 + json.len() + body);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&(json.len() as u32).to_le_bytes());
        out.extend_from_slice(&json);
        let mut f32s = |values: &mut dyn Iterator<Item = f64>| {
            for v in values {
                out.extend_from_slice(&(v as f32).to_le_bytes());
            }
        };
        f32s(&mut self.reference.iter().flatten().copied());
        let zero = [0.0; 3];
        f32s(&mut (0..n).flat_map(|i| *self.displacement.get(i).unwrap_or(&zero)));
        for t in &self.triangles {
            for &v in t {
                out.extend_from_slice(&(v as u32).to_le_bytes());
            }
        }
        for f in &self.fields {
            for i in 0..n {
                let v = f.values.get(i).copied().unwrap_or(f64::NAN) as f32;
                out.extend_from_slice(&v.to_le_bytes());
            }
        }
        out
    }

    /// Reads an encoding back (the tests' and scripts' side of the format).
    pub fn decode(bytes: &[u8]) -> Result<Self, ViewError> {
        if bytes.len() < 12 || &bytes[..8] != MAGIC {
            return Err(ViewError::Magic);
        }
        let h = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize;
        let head = bytes
            .get(12..12 + h)
            .ok_or(ViewError::Truncated("header"))?;
        let header: Header =
            serde_json::from_slice(head).map_err(|e| ViewError::Header(e.to_string()))?;
        let (n, m) = (header.vertices, header.triangles);
        let mut at = 12 + h;
        let mut words = |count: usize, what: &'static str| -> Result<Vec<[u8; 4]>, ViewError> {
            let end = count
                .checked_mul(4)
                .and_then(|b| b.checked_add(at))
                .ok_or(ViewError::Truncated(what))?;
            let slice = bytes.get(at..end).ok_or(ViewError::Truncated(what))?;
            at = end;
            Ok(slice
                .chunks_exact(4)
                .map(|c| [c[0], c[1], c[2], c[3]])
                .collect())
        };
        let triples = |w: Vec<[u8; 4]>| -> Vec<[f64; 3]> {
            let f = |b: [u8; 4]| f32::from_le_bytes(b) as f64;
            w.chunks_exact(3)
                .map(|c| [f(c[0]), f(c[1]), f(c[2])])
                .collect()
        };
        let reference = triples(words(3 * n, "positions")?);
        let displacement = triples(words(3 * n, "displacement")?);
        let mut triangles = Vec::with_capacity(m);
        for (k, c) in words(3 * m, "triangles")?.chunks_exact(3).enumerate() {
            let mut t = [0usize; 3];
            for (j, b) in c.iter().enumerate() {
                let v = u32::from_le_bytes(*b);
                if v as usize >= n {
                    return Err(ViewError::Index(k, v, n));
                }
                t[j] = v as usize;
            }
            triangles.push(t);
        }
        let mut fields = header.fields;
        for f in &mut fields {
            f.values = words(n, "fields")?
                .into_iter()
                .map(|b| f32::from_le_bytes(b) as f64)
                .collect();
        }
        Ok(Self {
            reference,
            displacement,
            triangles,
            fields,
        })
    }
}

/// The mean of an element value over the elements that touch each node (`0` for a node no
/// element touches): how a cell field becomes a smooth nodal one for colouring.
pub fn nodal_average<const K: usize>(
    n_nodes: usize,
    elements: &[[usize; K]],
    values: &[f64],
) -> Vec<f64> {
    let mut sum = vec![0.0; n_nodes];
    let mut count = vec![0u32; n_nodes];
    for (e, v) in elements.iter().zip(values) {
        for &a in e {
            if a < n_nodes {
                sum[a] += v;
                count[a] += 1;
            }
        }
    }
    sum.iter()
        .zip(&count)
        .map(|(s, &c)| if c == 0 { 0.0 } else { s / c as f64 })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_surface_survives_its_encoding_to_single_precision() {
        let s = ViewSurface {
            reference: vec![[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [0.0, 10.0, 0.0]],
            displacement: vec![[0.0, -1.5, 0.0], [0.25, 0.0, 0.0], [0.0, 0.0, 3.0]],
            triangles: vec![[0, 1, 2]],
            fields: vec![ViewField {
                name: "von_mises_kpa".into(),
                label: "von Mises stress".into(),
                unit: "kPa".into(),
                values: vec![0.1, 0.2, 0.3],
            }],
        };
        let bytes = s.encode();
        assert_eq!(&bytes[..8], MAGIC);
        let h = u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize;
        assert_eq!(h % 4, 0, "arrays must be 4-byte aligned for typed arrays");
        assert_eq!(bytes.len(), 12 + h + 4 * (18 + 3 + 3));
        let back = ViewSurface::decode(&bytes).unwrap();
        assert_eq!(back.triangles, s.triangles);
        assert_eq!(back.reference, s.reference);
        assert_eq!(back.displacement, s.displacement);
        assert_eq!(back.fields[0].name, "von_mises_kpa");
        for (a, b) in back.fields[0].values.iter().zip(&s.fields[0].values) {
            assert!((a - b).abs() < 1e-7);
        }
    }

    #[test]
    fn a_truncated_or_foreign_buffer_is_refused() {
        let s = ViewSurface {
            reference: vec![[0.0; 3]; 3],
            displacement: vec![[0.0; 3]; 3],
            triangles: vec![[0, 1, 2]],
            fields: Vec::new(),
        };
        let bytes = s.encode();
        assert!(matches!(
            ViewSurface::decode(&bytes[..bytes.len() - 4]),
            Err(ViewError::Truncated(_))
        ));
        assert!(matches!(
            ViewSurface::decode(b"solid x"),
            Err(ViewError::Magic)
        ));
        let mut bad = bytes.clone();
        let last = bad.len() - 4;
        bad[last..].copy_from_slice(&7u32.to_le_bytes());
        assert!(matches!(
            ViewSurface::decode(&bad),
            Err(ViewError::Index(0, 7, 3))
        ));
    }

    #[test]
    fn the_nodal_average_is_the_mean_of_the_touching_elements() {
        let v = nodal_average(4, &[[0, 1, 2], [1, 2, 3]], &[1.0, 3.0]);
        assert_eq!(v, vec![1.0, 2.0, 2.0, 3.0]);
        assert_eq!(nodal_average(2, &[[0, 0, 0]], &[5.0])[1], 0.0);
    }
}
