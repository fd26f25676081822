//! The NiftySim reader: the `<Model>` document into a [`NiftySimModel`], every number and
//! index checked (see the `niftysim` module docs).

use std::collections::BTreeMap;
use std::path::Path;

use super::{
    Constraint, ConstraintKind, ContactPlate, Dof, ElementSet, NiftyMaterial, NiftySimError,
    NiftySimModel, SystemParams,
};
use crate::diagnostics::{excerpt, Location};
use crate::xml::{self, Doc, Tokens};
use mammasim_fe::mesh::{cross, dot, sub};

/// Reads a NiftySim model file; errors in the content carry the path
/// ([`NiftySimError::InFile`]).
pub fn read_niftysim_file(path: &Path) -> Result<NiftySimModel, NiftySimError> {
    let bytes = std::fs::read(path).map_err(|source| NiftySimError::Io {
        path: path.to_owned(),
        source,
    })?;
    read_niftysim(&bytes).map_err(|e| NiftySimError::InFile {
        path: path.to_owned(),
        source: Box::new(e),
    })
}

/// Reads a NiftySim model from the bytes of its XML file.
pub fn read_niftysim(bytes: &[u8]) -> Result<NiftySimModel, NiftySimError> {
    let no_root = || NiftySimError::NotAModel {
        at: Location::of(bytes, bytes.len()),
        found: "no element".into(),
    };
    if bytes.iter().all(|c| c.is_ascii_whitespace()) {
        return Err(no_root());
    }
    let doc = xml::parse(bytes).map_err(NiftySimError::Xml)?;
    let ctx = Ctx { b: bytes, doc };
    let root = *ctx.doc.roots.first().ok_or_else(no_root)?;
    if ctx.name(root) != "Model" {
        return Err(NiftySimError::NotAModel {
            at: ctx.at(root),
            found: format!("<{}>", ctx.name(root)),
        });
    }
    for (name, what) in [
        ("VTKMesh", "a mesh read from a VTK file (<VTKMesh>)"),
        ("MSHMesh", "a mesh read from a .msh file (<MSHMesh>)"),
        ("SubModel", "a model assembled from sub-models (<SubModel>)"),
    ] {
        if let Some(e) = ctx.doc.child(root, name) {
            return Err(NiftySimError::Unsupported {
                at: ctx.at(e),
                element: "Model".into(),
                what: what.into(),
            });
        }
    }

    let system = ctx.system_params(root)?;
    let nodes = ctx.nodes(root)?;
    let (element_type, tets) = ctx.elements(root, nodes.len())?;
    let set_ids: Vec<usize> = ctx.doc.children(root, "ElementSet").collect();
    let element_sets = set_ids
        .iter()
        .enumerate()
        .map(|(i, &e)| ctx.element_set(e, i, tets.len()))
        .collect::<Result<Vec<_>, _>>()?;
    let constraint_ids: Vec<usize> = ctx.doc.children(root, "Constraint").collect();
    let constraints = constraint_ids
        .iter()
        .enumerate()
        .map(|(i, &e)| ctx.constraint(e, i, nodes.len()))
        .collect::<Result<Vec<_>, _>>()?;
    let plate_ids: Vec<usize> = ctx.doc.children(root, "ContactPlate").collect();
    let plates = plate_ids
        .iter()
        .enumerate()
        .map(|(j, &e)| ctx.plate(e, j, nodes.len()))
        .collect::<Result<Vec<_>, _>>()?;

    const READ: [&str; 6] = [
        "SystemParams",
        "Nodes",
        "Elements",
        "ElementSet",
        "Constraint",
        "ContactPlate",
    ];
    let mut ignored: Vec<String> = Vec::new();
    for &c in ctx.children(root) {
        let name = ctx.name(c);
        if !READ.contains(&name) && !ignored.iter().any(|n| n == name) {
            ignored.push(name.to_owned());
        }
    }

    Ok(NiftySimModel {
        system,
        element_type,
        nodes,
        tets,
        element_sets,
        constraints,
        plates,
        ignored,
    })
}

/// A count attribute: a number or `"all"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Count {
    All,
    N(usize),
}

/// The parsed document and the input it points into.
struct Ctx<'a> {
    b: &'a [u8],
    doc: Doc,
}

impl Ctx<'_> {
    fn name(&self, e: usize) -> &str {
        self.doc.name(e)
    }

    fn at(&self, e: usize) -> Location {
        Location::of(self.b, self.doc.pos(e))
    }

    fn children(&self, e: usize) -> &[usize] {
        self.doc
            .elems
            .get(e)
            .map(|x| x.children.as_slice())
            .unwrap_or(&[])
    }

    fn attr(&self, e: usize, name: &str) -> Option<&str> {
        self.doc.attr(e, name)
    }

    fn tokens(&self, e: usize) -> Tokens<'_> {
        self.doc.tokens(self.b, e)
    }

    fn need_child(
        &self,
        e: usize,
        path: &str,
        child: &'static str,
    ) -> Result<usize, NiftySimError> {
        self.doc
            .child(e, child)
            .ok_or_else(|| NiftySimError::MissingElement {
                at: self.at(e),
                element: path.to_owned(),
                child,
            })
    }

    fn need_attr(
        &self,
        e: usize,
        path: &str,
        attribute: &'static str,
    ) -> Result<&str, NiftySimError> {
        self.attr(e, attribute)
            .ok_or_else(|| NiftySimError::MissingAttribute {
                at: self.at(e),
                element: path.to_owned(),
                attribute,
            })
    }

    fn bad_attr(
        &self,
        e: usize,
        path: &str,
        attribute: &'static str,
        value: &str,
        expected: &str,
    ) -> NiftySimError {
        NiftySimError::BadAttribute {
            at: self.at(e),
            element: path.to_owned(),
            attribute,
            value: value.to_owned(),
            expected: expected.to_owned(),
        }
    }

    /// A count attribute (`"all"` or a non-negative integer), `None` when absent.
    fn count_attr(
        &self,
        e: usize,
        path: &str,
        attribute: &'static str,
    ) -> Result<Option<Count>, NiftySimError> {
        match self.attr(e, attribute) {
            None => Ok(None),
            Some(v) if v.trim() == "all" => Ok(Some(Count::All)),
            Some(v) => v
                .trim()
                .parse::<usize>()
                .map(|n| Some(Count::N(n)))
                .map_err(|_| {
                    self.bad_attr(e, path, attribute, v, "a non-negative integer or \"all\"")
                }),
        }
    }

    /// A required numeric count attribute.
    fn number_attr(
        &self,
        e: usize,
        path: &str,
        attribute: &'static str,
    ) -> Result<usize, NiftySimError> {
        let v = self.need_attr(e, path, attribute)?;
        v.trim()
            .parse::<usize>()
            .map_err(|_| self.bad_attr(e, path, attribute, v, "a non-negative integer"))
    }

    /// All numbers of the element's text (finite).
    fn floats(&self, e: usize, path: &str) -> Result<Vec<f64>, NiftySimError> {
        self.tokens(e)
            .enumerate()
            .map(|(i, (pos, tok))| {
                std::str::from_utf8(tok)
                    .ok()
                    .and_then(|s| s.parse::<f64>().ok())
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| NiftySimError::BadNumber {
                        at: Location::of(self.b, pos),
                        element: path.to_owned(),
                        index: i,
                        expected: "a finite number",
                        found: excerpt(&String::from_utf8_lossy(tok)),
                    })
            })
            .collect()
    }

    /// All indices of the element's text (non-negative integers).
    fn indices(&self, e: usize, path: &str) -> Result<Vec<usize>, NiftySimError> {
        self.tokens(e)
            .enumerate()
            .map(|(i, (pos, tok))| {
                std::str::from_utf8(tok)
                    .ok()
                    .and_then(|s| s.parse::<usize>().ok())
                    .ok_or_else(|| NiftySimError::BadNumber {
                        at: Location::of(self.b, pos),
                        element: path.to_owned(),
                        index: i,
                        expected: "a non-negative integer index",
                        found: excerpt(&String::from_utf8_lossy(tok)),
                    })
            })
            .collect()
    }

    /// Exactly `N` numbers.
    fn fixed<const N: usize>(
        &self,
        e: usize,
        path: &str,
        what: &str,
    ) -> Result<[f64; N], NiftySimError> {
        let v = self.floats(e, path)?;
        <[f64; N]>::try_from(v.as_slice()).map_err(|_| NiftySimError::Count {
            at: self.at(e),
            element: path.to_owned(),
            what: what.to_owned(),
            expected: N,
            found: v.len(),
        })
    }

    /// Exactly one number in the required child `child` of `e`.
    fn scalar_child(
        &self,
        e: usize,
        path: &str,
        child: &'static str,
    ) -> Result<f64, NiftySimError> {
        let c = self.need_child(e, path, child)?;
        let [v] = self.fixed::<1>(c, &format!("{path}/{child}"), "numbers")?;
        Ok(v)
    }

    /// Exactly one number in the child `child` of `e`, when present.
    fn opt_scalar_child(
        &self,
        e: usize,
        path: &str,
        child: &'static str,
    ) -> Result<Option<f64>, NiftySimError> {
        match self.doc.child(e, child) {
            None => Ok(None),
            Some(_) => self.scalar_child(e, path, child).map(Some),
        }
    }

    /// A 3-vector in the required child `child` of `e`.
    fn vec3_child(
        &self,
        e: usize,
        path: &str,
        child: &'static str,
    ) -> Result<[f64; 3], NiftySimError> {
        let c = self.need_child(e, path, child)?;
        self.fixed::<3>(c, &format!("{path}/{child}"), "vector components")
    }

    /// Checks `ids` (read from the text of `e`, in order) against `limit`.
    fn check_range(
        &self,
        e: usize,
        path: &str,
        ids: &[usize],
        limit: usize,
        kind: &'static str,
    ) -> Result<(), NiftySimError> {
        match ids.iter().position(|&v| v >= limit) {
            None => Ok(()),
            Some(i) => {
                let pos = self.tokens(e).nth(i).map(|(p, _)| p).unwrap_or(0);
                Err(NiftySimError::IndexOutOfRange {
                    at: Location::of(self.b, pos),
                    element: path.to_owned(),
                    index: i,
                    kind,
                    value: ids[i],
                    limit,
                })
            }
        }
    }

    /// The ids of a list with count attribute `attribute` = `count` on `owner`, whose values are
    /// the text of `list` (`None`: no list element, which must then be a `<Nodes>` child of
    /// `owner`): all ids, explicit ids, or `count` consecutive ids from a single given one.
    #[allow(clippy::too_many_arguments)]
    fn id_list(
        &self,
        owner: usize,
        owner_path: &str,
        list: Option<(usize, &str)>,
        attribute: &'static str,
        count: Count,
        limit: usize,
        kind: &'static str,
    ) -> Result<Vec<usize>, NiftySimError> {
        let n = match count {
            // NiftySim ignores a listing when the count is "all".
            Count::All => return Ok((0..limit).collect()),
            Count::N(n) => n,
        };
        let (e, path) = match list {
            Some((e, path)) => (e, path),
            None if n == 0 => return Ok(Vec::new()),
            None => {
                return Err(NiftySimError::MissingElement {
                    at: self.at(owner),
                    element: owner_path.to_owned(),
                    child: "Nodes",
                })
            }
        };
        let ids = self.indices(e, path)?;
        if ids.len() == n {
            self.check_range(e, path, &ids, limit, kind)?;
            return Ok(ids);
        }
        if ids.len() == 1 && n > 1 {
            let start = ids[0];
            return match start.checked_add(n).filter(|&end| end <= limit) {
                Some(end) => Ok((start..end).collect()),
                None => {
                    let pos = self.tokens(e).next().map(|(p, _)| p).unwrap_or(0);
                    Err(NiftySimError::IndexOutOfRange {
                        at: Location::of(self.b, pos),
                        element: path.to_owned(),
                        index: 0,
                        kind,
                        value: start.saturating_add(n - 1),
                        limit,
                    })
                }
            };
        }
        Err(NiftySimError::Count {
            at: self.at(e),
            element: path.to_owned(),
            what: format!("{kind} indices ({attribute}=\"{n}\")"),
            expected: n,
            found: ids.len(),
        })
    }

    fn system_params(&self, root: usize) -> Result<SystemParams, NiftySimError> {
        let sp = self.need_child(root, "Model", "SystemParams")?;
        let path = "Model/SystemParams";
        let do_deformable_collision = self
            .opt_scalar_child(sp, path, "DoDeformableCollision")?
            .map(|v| v != 0.0);
        const KNOWN: [&str; 5] = [
            "TimeStep",
            "TotalTime",
            "DampingCoeff",
            "Density",
            "DoDeformableCollision",
        ];
        let mut other = BTreeMap::new();
        for &c in self.children(sp) {
            let name = self.name(c);
            if !KNOWN.contains(&name) {
                let text: Vec<String> = self
                    .tokens(c)
                    .map(|(_, t)| String::from_utf8_lossy(t).into_owned())
                    .collect();
                other.insert(name.to_owned(), text.join(" "));
            }
        }
        Ok(SystemParams {
            time_step: self.scalar_child(sp, path, "TimeStep")?,
            total_time: self.scalar_child(sp, path, "TotalTime")?,
            damping_coeff: self.opt_scalar_child(sp, path, "DampingCoeff")?,
            density: self.opt_scalar_child(sp, path, "Density")?,
            do_deformable_collision,
            other,
        })
    }

    fn nodes(&self, root: usize) -> Result<Vec<[f64; 3]>, NiftySimError> {
        let e = self.need_child(root, "Model", "Nodes")?;
        let path = "Model/Nodes";
        match self.attr(e, "DOF") {
            Some(d) if d.trim() != "3" => {
                return Err(self.bad_attr(e, path, "DOF", d, "3 (solid elements)"))
            }
            _ => {}
        }
        let n = self.number_attr(e, path, "NumNodes")?;
        let v = self.floats(e, path)?;
        if v.len() % 3 != 0 || v.len() / 3 != n {
            return Err(NiftySimError::Count {
                at: self.at(e),
                element: path.into(),
                what: format!("coordinates (3 per node, NumNodes=\"{n}\")"),
                expected: n.saturating_mul(3),
                found: v.len(),
            });
        }
        Ok(v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
    }

    fn elements(
        &self,
        root: usize,
        n_nodes: usize,
    ) -> Result<(String, Vec<[usize; 4]>), NiftySimError> {
        let e = self.need_child(root, "Model", "Elements")?;
        let path = "Model/Elements";
        let ty = self.need_attr(e, path, "Type")?.trim().to_owned();
        if ty != "T4" && ty != "T4ANP" {
            return Err(NiftySimError::UnsupportedElementType {
                at: self.at(e),
                element_type: ty,
            });
        }
        let n = self.number_attr(e, path, "NumEls")?;
        let ids = self.indices(e, path)?;
        if ids.len() % 4 != 0 || ids.len() / 4 != n {
            return Err(NiftySimError::Count {
                at: self.at(e),
                element: path.into(),
                what: format!("node indices (4 per {ty} element, NumEls=\"{n}\")"),
                expected: n.saturating_mul(4),
                found: ids.len(),
            });
        }
        self.check_range(e, path, &ids, n_nodes, "node")?;
        let tets = ids
            .chunks_exact(4)
            .map(|c| [c[0], c[1], c[2], c[3]])
            .collect();
        Ok((ty, tets))
    }

    fn element_set(
        &self,
        e: usize,
        i: usize,
        n_elements: usize,
    ) -> Result<ElementSet, NiftySimError> {
        let path = format!("Model/ElementSet[{i}]");
        let size =
            self.count_attr(e, &path, "Size")?
                .ok_or_else(|| NiftySimError::MissingAttribute {
                    at: self.at(e),
                    element: path.clone(),
                    attribute: "Size",
                })?;
        if let Count::N(n) = size {
            if n > n_elements {
                return Err(self.bad_attr(
                    e,
                    &path,
                    "Size",
                    &n.to_string(),
                    &format!("at most the number of elements, {n_elements}"),
                ));
            }
        }
        let m = self.need_child(e, &path, "Material")?;
        let mpath = format!("{path}/Material");
        let material = self.material(m, &mpath)?;
        let density = self.opt_scalar_child(m, &mpath, "Density")?;
        let elements = self.id_list(
            e,
            &path,
            Some((e, path.as_str())),
            "Size",
            size,
            n_elements,
            "element",
        )?;
        Ok(ElementSet {
            material,
            density,
            elements,
        })
    }

    fn material(&self, m: usize, path: &str) -> Result<NiftyMaterial, NiftySimError> {
        let ty = self.need_attr(m, path, "Type")?.trim().to_owned();
        let ep = self.need_child(m, path, "ElasticParams")?;
        let ep_path = format!("{path}/ElasticParams");
        let params = self.floats(ep, &ep_path)?;
        if let Some(np) = self.attr(ep, "NumParams") {
            let n = np.trim().parse::<usize>().map_err(|_| {
                self.bad_attr(ep, &ep_path, "NumParams", np, "a non-negative integer")
            })?;
            if n != params.len() {
                return Err(NiftySimError::Count {
                    at: self.at(ep),
                    element: ep_path,
                    what: format!("elastic parameters (NumParams=\"{n}\")"),
                    expected: n,
                    found: params.len(),
                });
            }
        }
        if ty == "NH" {
            return match params.as_slice() {
                &[mu, k] => Ok(NiftyMaterial::NeoHookean { mu, k }),
                _ => Err(NiftySimError::BadValue {
                    at: self.at(ep),
                    element: ep_path,
                    expected: "2 elastic parameters (mu, K) for Type=\"NH\"".into(),
                    found: format!("{} parameters", params.len()),
                }),
            };
        }
        let visco_params = match self.doc.child(m, "ViscoParams") {
            Some(v) => self.floats(v, &format!("{path}/ViscoParams"))?,
            None => Vec::new(),
        };
        Ok(NiftyMaterial::Other {
            name: ty,
            elastic_params: params,
            visco_params,
        })
    }

    /// The nodes of a constraint with a `NumNodes` attribute and a `<Nodes>` child.
    fn constraint_nodes(
        &self,
        c: usize,
        path: &str,
        n_nodes: usize,
    ) -> Result<Vec<usize>, NiftySimError> {
        let count = self.count_attr(c, path, "NumNodes")?.ok_or_else(|| {
            NiftySimError::MissingAttribute {
                at: self.at(c),
                element: path.to_owned(),
                attribute: "NumNodes",
            }
        })?;
        let npath = format!("{path}/Nodes");
        let list = self.doc.child(c, "Nodes").map(|e| (e, npath.as_str()));
        self.id_list(c, path, list, "NumNodes", count, n_nodes, "node")
    }

    fn dof(&self, c: usize, path: &str) -> Result<Dof, NiftySimError> {
        match self.attr(c, "DOF").map(str::trim) {
            None | Some("all") => Ok(Dof::All),
            Some("0") => Ok(Dof::X),
            Some("1") => Ok(Dof::Y),
            Some("2") => Ok(Dof::Z),
            Some(v) => Err(self.bad_attr(c, path, "DOF", v, "0, 1, 2 or \"all\"")),
        }
    }

    /// `<Magnitudes>` of a Disp or Force constraint on `n` nodes, when present.
    fn magnitudes(
        &self,
        c: usize,
        path: &str,
        n: usize,
    ) -> Result<Option<Vec<f64>>, NiftySimError> {
        let Some(m) = self.doc.child(c, "Magnitudes") else {
            return Ok(None);
        };
        let mpath = format!("{path}/Magnitudes");
        let ty = self.need_attr(m, &mpath, "Type")?.trim().to_owned();
        let (what, expected) = match ty.as_str() {
            "UNIFORM" => ("values (Type=\"UNIFORM\")", 1),
            "DIFFORM" => ("values (Type=\"DIFFORM\", one per node)", n),
            other => {
                return Err(NiftySimError::Unsupported {
                    at: self.at(m),
                    element: mpath,
                    what: format!("Type=\"{other}\" (only UNIFORM and DIFFORM)"),
                })
            }
        };
        let values = self.floats(m, &mpath)?;
        if values.len() != expected {
            return Err(NiftySimError::Count {
                at: self.at(m),
                element: mpath,
                what: what.to_owned(),
                expected,
                found: values.len(),
            });
        }
        Ok(Some(if ty == "UNIFORM" {
            vec![values[0]; n]
        } else {
            values
        }))
    }

    fn constraint(&self, c: usize, i: usize, n_nodes: usize) -> Result<Constraint, NiftySimError> {
        let path = format!("Model/Constraint[{i}]");
        let ty = self.need_attr(c, &path, "Type")?.trim().to_owned();
        let load_shape = self.attr(c, "LoadShape").map(|s| s.trim().to_owned());
        let node_based = matches!(ty.as_str(), "Fix" | "Disp" | "Force" | "Gravity");
        let nodes = if node_based {
            if self.attr(c, "SpecType").map(str::trim) == Some("NORMAL") {
                return Err(NiftySimError::Unsupported {
                    at: self.at(c),
                    element: path,
                    what: "SpecType=\"NORMAL\" (nodes selected by a surface normal)".into(),
                });
            }
            self.constraint_nodes(c, &path, n_nodes)?
        } else if self.attr(c, "NumNodes").is_some() {
            self.constraint_nodes(c, &path, n_nodes)?
        } else {
            Vec::new()
        };
        let kind = match ty.as_str() {
            "Fix" => ConstraintKind::Fix {
                dof: self.dof(c, &path)?,
            },
            "Disp" => ConstraintKind::Disp {
                dof: self.dof(c, &path)?,
                magnitudes: self.magnitudes(c, &path, nodes.len())?,
            },
            "Force" => ConstraintKind::Force {
                dof: self.dof(c, &path)?,
                magnitudes: self.magnitudes(c, &path, nodes.len())?,
            },
            "Gravity" => {
                let magnitude = self.scalar_child(c, &path, "AccelerationMagnitude")?;
                let d = self.vec3_child(c, &path, "AccelerationDirection")?;
                let len = dot(d, d).sqrt();
                let nonzero = len > 0.0 && len.is_finite();
                if !nonzero {
                    let e = self.need_child(c, &path, "AccelerationDirection")?;
                    return Err(NiftySimError::BadValue {
                        at: self.at(e),
                        element: format!("{path}/AccelerationDirection"),
                        expected: "a nonzero direction".into(),
                        found: format!("{d:?}"),
                    });
                }
                ConstraintKind::Gravity {
                    magnitude,
                    direction: [d[0] / len, d[1] / len, d[2] / len],
                }
            }
            _ => ConstraintKind::Other { name: ty },
        };
        Ok(Constraint {
            kind,
            nodes,
            load_shape,
        })
    }

    fn plate(&self, p: usize, j: usize, n_nodes: usize) -> Result<ContactPlate, NiftySimError> {
        let path = format!("Model/ContactPlate[{j}]");
        let a = self.vec3_child(p, &path, "a")?;
        let b = self.vec3_child(p, &path, "b")?;
        let c = self.vec3_child(p, &path, "c")?;
        let disp = self.vec3_child(p, &path, "Disp")?;
        let ab = sub(b, a);
        let ac = sub(c, a);
        let n = cross(ab, ac);
        let scale = dot(ab, ab).sqrt() * dot(ac, ac).sqrt();
        let spans = dot(n, n).sqrt() > 1e-12 * scale;
        if !spans {
            return Err(NiftySimError::DegeneratePlate {
                at: self.at(p),
                element: path,
            });
        }
        let slaves = match self.doc.child(p, "SlvNodes") {
            None => Vec::new(),
            Some(s) => {
                let spath = format!("{path}/SlvNodes");
                let ids = self.indices(s, &spath)?;
                if let Some(v) = self.attr(s, "NumNodes") {
                    let n = v.trim().parse::<usize>().map_err(|_| {
                        self.bad_attr(s, &spath, "NumNodes", v, "a non-negative integer")
                    })?;
                    if n != ids.len() {
                        return Err(NiftySimError::Count {
                            at: self.at(s),
                            element: spath,
                            what: format!("node indices (NumNodes=\"{n}\")"),
                            expected: n,
                            found: ids.len(),
                        });
                    }
                }
                self.check_range(s, &spath, &ids, n_nodes, "node")?;
                ids
            }
        };
        Ok(ContactPlate {
            a,
            b,
            c,
            disp,
            slaves,
        })
    }
}
