//! Implants as a surgeon chooses them: volume, base width, projection, profile (a catalogue's
//! entry: `mammasim_jobs::implant_catalogue`). An implant's rest shape is the dome
//!
//! ```text
//! z(r) = P (1 − (r / R)²)^k,   R = W / 2,   V = π R² P / (k + 1)                       (1)
//! ```
//!
//! whose exponent `k` makes its volume the entry's (`k = 1/2` for the catalogue's), or the
//! closed surface of a scanned or designed implant, in its own frame (base on `z = 0`, its
//! axis `+z` through the origin), whose height over a base point is the length of the line
//! along `z` through it that lies inside.

use mammasim_fe::surface::Surface;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// One implant: its volume, base width and projection (and its surface, when given as one).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ImplantShape {
    pub id: String,
    pub profile: String,
    pub volume_ml: f64,
    pub width_mm: f64,
    pub projection_mm: f64,
    #[serde(skip)]
    #[schemars(skip)]
    pub surface: Option<Arc<Surface>>,
}

/// The smallest and largest exponent `k` of Eq. 1 taken: from a flat-topped disc to a
/// pointed cone's volume.
pub const EXPONENT_RANGE: (f64, f64) = (0.05, 3.0);

impl ImplantShape {
    /// `k` of Eq. 1.
    pub fn exponent(&self) -> f64 {
        let r = 0.5 * self.width_mm;
        std::f64::consts::PI * r * r * self.projection_mm / (1000.0 * self.volume_ml) - 1.0
    }

    /// An implant given by its closed surface in its own frame: its volume (the surface's,
    /// outward oriented), width (twice its largest distance from the axis) and projection
    /// (its height).
    pub fn from_surface(id: &str, surface: Surface) -> Result<Self, String> {
        let mut edges: std::collections::HashMap<[usize; 2], i32> = Default::default();
        for t in &surface.triangles {
            if t.iter().any(|&v| v >= surface.vertices.len()) {
                return Err("a triangle names a missing vertex".into());
            }
            for j in 0..3 {
                // a closed, consistently oriented surface has every edge once each way
                let (a, b) = (t[j], t[(j + 1) % 3]);
                *edges.entry([a.min(b), a.max(b)]).or_default() += if a < b { 1 } else { -1 };
            }
        }
        if surface.triangles.is_empty() || edges.values().any(|&n| n != 0) {
            return Err("the implant's surface must be closed and consistently oriented".into());
        }
        let volume: f64 = surface
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| nalgebra::Vector3::from(surface.vertices[v]));
                a.dot(&b.cross(&c)) / 6.0
            })
            .sum();
        if volume.is_nan() || volume <= 0.0 {
            return Err(format!(
                "the implant's surface encloses {volume:.1} mm³: orient it outwards"
            ));
        }
        let width = 2.0
            * surface
                .vertices
                .iter()
                .map(|v| v[0].hypot(v[1]))
                .fold(0.0, f64::max);
        let (lo, hi) = surface
            .vertices
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                (l.min(v[2]), h.max(v[2]))
            });
        if lo.abs() > 0.05 * (hi - lo) {
            return Err(format!(
                "the implant's base should lie on z = 0 in its own frame (it starts at z = {lo:.1} \
                 mm)"
            ));
        }
        Ok(Self {
            id: id.to_string(),
            profile: "surface".into(),
            volume_ml: volume / 1000.0,
            width_mm: width,
            projection_mm: hi - lo,
            surface: Some(Arc::new(surface)),
        })
    }

    /// Why these dimensions are not an implant's, if they are not: positive and finite, and a
    /// volume a dome of that width and projection can hold (Eq. 1 with `k` in
    /// [`EXPONENT_RANGE`]; a surface's own volume needs no dome).
    pub fn check(&self) -> Result<(), String> {
        let dims = [self.volume_ml, self.width_mm, self.projection_mm];
        if !dims.iter().all(|v| v.is_finite() && *v > 0.0) {
            return Err("volume, width and projection must be positive".into());
        }
        if self.surface.is_some() {
            return Ok(());
        }
        let k = self.exponent();
        let (lo, hi) = EXPONENT_RANGE;
        if !(lo..=hi).contains(&k) {
            let r = 0.5 * self.width_mm;
            let cylinder = std::f64::consts::PI * r * r * self.projection_mm / 1000.0;
            return Err(format!(
                "{} mL does not fit a dome {} mm wide and {} mm high (between {:.0} and {:.0} mL)",
                self.volume_ml,
                self.width_mm,
                self.projection_mm,
                cylinder / (1.0 + hi),
                cylinder / (1.0 + lo)
            ));
        }
        Ok(())
    }

    /// The implant's height over the base point `(a, b)` of its own frame, mm: the dome's
    /// (Eq. 1), or the length of the line along `z` through it inside the surface.
    pub fn height_at(&self, a: f64, b: f64) -> f64 {
        match &self.surface {
            None => self.height(a.hypot(b)),
            Some(s) => {
                // the crossings of the vertical line with the triangles, in z; inside between
                // the first and the last (a surface convex along z, as an implant's)
                let mut zs: Vec<f64> = Vec::new();
                for t in &s.triangles {
                    let [p, q, r] = t.map(|v| s.vertices[v]);
                    let d = (q[0] - p[0]) * (r[1] - p[1]) - (r[0] - p[0]) * (q[1] - p[1]);
                    if d.abs() < 1e-14 {
                        continue;
                    }
                    let u = ((a - p[0]) * (r[1] - p[1]) - (r[0] - p[0]) * (b - p[1])) / d;
                    let v = ((q[0] - p[0]) * (b - p[1]) - (a - p[0]) * (q[1] - p[1])) / d;
                    if u >= 0.0 && v >= 0.0 && u + v <= 1.0 {
                        zs.push(p[2] + u * (q[2] - p[2]) + v * (r[2] - p[2]));
                    }
                }
                let (lo, hi) = zs
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &z| {
                        (l.min(z), h.max(z))
                    });
                if hi > lo {
                    hi - lo
                } else {
                    0.0
                }
            }
        }
    }

    /// The dome of Eq. 1 as a closed, outward surface in the implant's frame (an STL of the
    /// nominal implant): `rings` rings from the apex to the base's rim, `segments` around, a
    /// flat base.
    pub fn dome_surface(&self, rings: usize, segments: usize) -> Surface {
        let (r, (n, m)) = (0.5 * self.width_mm, (rings.max(1), segments.max(3)));
        let mut vertices = vec![[0.0, 0.0, self.projection_mm]];
        for i in 1..=n {
            // rings evenly in the angle of the k = 1/2 half-ellipsoid: fine near the rim
            let rho = (std::f64::consts::FRAC_PI_2 * i as f64 / n as f64).sin();
            for j in 0..m {
                let ph = std::f64::consts::TAU * j as f64 / m as f64;
                vertices.push([r * rho * ph.cos(), r * rho * ph.sin(), self.height(r * rho)]);
            }
        }
        let ring = |i: usize, j: usize| 1 + (i - 1) * m + j % m;
        let mut triangles: Vec<[usize; 3]> =
            (0..m).map(|j| [0, ring(1, j), ring(1, j + 1)]).collect();
        for i in 1..n {
            for j in 0..m {
                let (a, b, c, d) = (
                    ring(i, j),
                    ring(i, j + 1),
                    ring(i + 1, j),
                    ring(i + 1, j + 1),
                );
                triangles.extend([[a, c, d], [a, d, b]]);
            }
        }
        vertices.push([0.0, 0.0, 0.0]);
        let centre = vertices.len() - 1;
        triangles.extend((0..m).map(|j| [centre, ring(n, j + 1), ring(n, j)]));
        Surface {
            vertices,
            triangles,
        }
    }

    /// The dome's height at `r` mm from its axis (Eq. 1), mm.
    pub fn height(&self, r: f64) -> f64 {
        let rr = r / (0.5 * self.width_mm);
        if rr >= 1.0 {
            return 0.0;
        }
        self.projection_mm * (1.0 - rr * rr).powf(self.exponent())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A dome's volume by quadrature in r, `2 π ∫ z r dr`, mL.
    pub fn dome_volume_ml(e: &ImplantShape) -> f64 {
        let n = 20000;
        let r = 0.5 * e.width_mm;
        (0..n)
            .map(|i| {
                let x = (i as f64 + 0.5) / n as f64 * r;
                2.0 * std::f64::consts::PI * e.height(x) * x * r / n as f64
            })
            .sum::<f64>()
            / 1000.0
    }

    #[test]
    fn a_dome_holds_its_volume_and_an_impossible_one_is_refused() {
        for (w, p, v) in [
            (130.0, 40.0, 350.0),
            (110.0, 50.0, 300.0),
            (140.0, 30.0, 240.0),
        ] {
            let e = ImplantShape {
                id: "test".into(),
                profile: "moderate".into(),
                volume_ml: v,
                width_mm: w,
                projection_mm: p,
                surface: None,
            };
            e.check().unwrap();
            assert!((dome_volume_ml(&e) - v).abs() < 0.005 * v, "{e:?}");
            assert_eq!(e.height(0.0), p);
            assert_eq!(e.height(0.5 * w), 0.0);
        }
        let flat = ImplantShape {
            id: "flat".into(),
            profile: "low".into(),
            volume_ml: 350.0,
            width_mm: 130.0,
            projection_mm: 5.0,
            surface: None,
        };
        assert!(flat.check().unwrap_err().contains("does not fit"));
    }

    /// A scanned implant's surface gives its dimensions and its height at every base point:
    /// a finely faceted half-ellipsoid is the k = 1/2 dome of the same width and height.
    #[test]
    fn an_implant_surface_is_measured_and_its_height_read_along_its_axis() {
        let (r, p) = (53.0, 34.0);
        let nominal = ImplantShape {
            id: "dome".into(),
            profile: "moderate".into(),
            volume_ml: 2.0 / 3.0 * std::f64::consts::PI * r * r * p / 1000.0,
            width_mm: 2.0 * r,
            projection_mm: p,
            surface: None,
        };
        let half_ellipsoid = |_: f64, _: f64, n: usize, m: usize| nominal.dome_surface(n, m);
        let s = ImplantShape::from_surface("scan", half_ellipsoid(r, p, 40, 96)).unwrap();
        let exact = 2.0 / 3.0 * std::f64::consts::PI * r * r * p / 1000.0;
        assert!(
            (s.volume_ml - exact).abs() < 0.005 * exact,
            "{} vs {exact}",
            s.volume_ml
        );
        assert!((s.width_mm - 2.0 * r).abs() < 1e-9 && (s.projection_mm - p).abs() < 1e-9);
        s.check().unwrap();
        let dome = ImplantShape {
            surface: None,
            volume_ml: exact,
            ..s.clone()
        };
        for (a, b) in [(0.0, 0.0), (20.0, -10.0), (-35.0, 30.0), (60.0, 0.0)] {
            let (h, d) = (s.height_at(a, b), dome.height_at(a, b));
            assert!((h - d).abs() < 0.01 * p, "at ({a}, {b}): {h} vs {d}");
        }
        // open, or inside out, it is refused
        let mut open = half_ellipsoid(r, p, 8, 16);
        open.triangles.pop();
        assert!(ImplantShape::from_surface("open", open).is_err());
        let mut inside_out = half_ellipsoid(r, p, 8, 16);
        inside_out.triangles.iter_mut().for_each(|t| t.swap(1, 2));
        assert!(ImplantShape::from_surface("inside out", inside_out)
            .unwrap_err()
            .contains("orient"));
    }
}
