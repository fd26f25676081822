//! The one resolver of the data a job names ([`crate::source`]): built-in subjects, inline
//! data, files next to the spec (the command line) and uploads (the service, which fetches
//! them from its store before compiling). [`JobSpec::compile`](crate::JobSpec::compile) asks
//! through the [`Inputs`] trait, once per source.

use crate::builtin::{Builtins, NAMES};
use crate::marker_trace::MarkerTrace;
use crate::source::{GroupedSurfaceSource, MeshSource, SurfaceSource, TraceSource};
use crate::spec_error::SpecError;
use mammasim_fe::mesh::Mesh;
use mammasim_fe::surface::{GroupedSurface, Surface};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// What a compile asks for; `pointer` is where the source sits in the job (errors name the
/// source's own field below it: `/lesion/mesh/file`).
pub trait Inputs {
    fn mesh(&self, source: &MeshSource, pointer: &str) -> Result<Mesh, SpecError>;
    fn surface(&self, source: &SurfaceSource, pointer: &str) -> Result<Surface, SpecError>;
    /// A grouped surface (a designer's bra).
    fn grouped_surface(
        &self,
        source: &GroupedSurfaceSource,
        pointer: &str,
    ) -> Result<GroupedSurface, SpecError>;
    /// A recorded trace (not a synthetic one: that is made when the job runs).
    fn trace(&self, source: &TraceSource, pointer: &str) -> Result<MarkerTrace, SpecError>;
}

/// An upload a job refers to, for the service to fetch before it compiles.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Upload {
    Mesh { id: String, pointer: String },
    Trace { id: String, pointer: String },
}

/// Resolves sources for the command line ([`Resolver::files`]: files relative to the spec's
/// folder, no uploads) and the service ([`Resolver::uploads`]: no files from the server's
/// disk, uploads given beforehand).
pub struct Resolver<'a> {
    builtins: &'a Builtins,
    base_dir: Option<PathBuf>,
    meshes: BTreeMap<String, Mesh>,
    traces: BTreeMap<String, MarkerTrace>,
}

impl<'a> Resolver<'a> {
    pub fn files(builtins: &'a Builtins, base_dir: impl Into<PathBuf>) -> Self {
        Self {
            builtins,
            base_dir: Some(base_dir.into()),
            meshes: BTreeMap::new(),
            traces: BTreeMap::new(),
        }
    }

    pub fn uploads(builtins: &'a Builtins) -> Self {
        Self {
            builtins,
            base_dir: None,
            meshes: BTreeMap::new(),
            traces: BTreeMap::new(),
        }
    }

    /// An uploaded mesh, fetched by the caller.
    pub fn with_mesh(&mut self, id: &str, mesh: Mesh) -> &mut Self {
        self.meshes.insert(id.to_string(), mesh);
        self
    }

    /// An uploaded trace, fetched by the caller.
    pub fn with_trace(&mut self, id: &str, trace: MarkerTrace) -> &mut Self {
        self.traces.insert(id.to_string(), trace);
        self
    }

    fn file(&self, file: &str, pointer: &str, what: &str) -> Result<PathBuf, SpecError> {
        match &self.base_dir {
            Some(dir) => Ok(dir.join(file)),
            None => Err(SpecError::new(
                format!("{pointer}/file"),
                format!(
                    "the service does not read files from its own disk: upload the {what} or \
                     give it inline"
                ),
            )),
        }
    }
}

impl Inputs for Resolver<'_> {
    fn mesh(&self, source: &MeshSource, pointer: &str) -> Result<Mesh, SpecError> {
        match source {
            MeshSource::Named(name) => self.builtins.get(name).cloned().ok_or_else(|| {
                SpecError::new(
                    pointer,
                    format!("unknown built-in mesh '{name}': use one of {NAMES:?}, an upload or an inline mesh"),
                )
            }),
            MeshSource::File { file } => {
                let path = self.file(file, pointer, "mesh")?;
                mammasim_io::mesh_file::read_mesh_file(&path).map_err(|e| {
                    SpecError::new(format!("{pointer}/file"), format!("{}: {e}", path.display()))
                })
            }
            MeshSource::Inline { inline } => {
                mammasim_io::json_mesh::read_json_mesh(&inline.to_string())
                    .map_err(|e| SpecError::new(format!("{pointer}/inline"), e.to_string()))
            }
            MeshSource::Phantom { phantom } => phantom.mesh(pointer),
            MeshSource::Uploaded { id } => self.meshes.get(id).cloned().ok_or_else(|| {
                SpecError::new(
                    format!("{pointer}/id"),
                    match self.base_dir {
                        Some(_) => "uploaded meshes live in the service; give the command line a file"
                            .to_string(),
                        None => format!("no uploaded mesh with id '{id}'"),
                    },
                )
            }),
        }
    }

    fn surface(&self, source: &SurfaceSource, pointer: &str) -> Result<Surface, SpecError> {
        match source {
            SurfaceSource::File { file } => {
                let path = self.file(file, pointer, "surface")?;
                mammasim_io::surface::read_surface_file(&path)
                    .map_err(|e| SpecError::new(format!("{pointer}/file"), e.to_string()))
            }
            SurfaceSource::Inline {
                vertices,
                triangles,
            } => Ok(Surface {
                vertices: vertices.clone(),
                triangles: triangles.clone(),
            }),
        }
    }

    fn grouped_surface(
        &self,
        source: &GroupedSurfaceSource,
        pointer: &str,
    ) -> Result<GroupedSurface, SpecError> {
        match source {
            GroupedSurfaceSource::File { file } => {
                let path = self.file(file, pointer, "surface")?;
                let bytes = std::fs::read(&path).map_err(|e| {
                    SpecError::new(
                        format!("{pointer}/file"),
                        format!("{}: {e}", path.display()),
                    )
                })?;
                mammasim_io::surface::read_obj_groups(&bytes).map_err(|e| {
                    SpecError::new(
                        format!("{pointer}/file"),
                        format!("{}: {e}", path.display()),
                    )
                })
            }
            GroupedSurfaceSource::Inline {
                vertices,
                triangles,
                groups,
            } => {
                if groups.len() != triangles.len() {
                    return Err(SpecError::new(
                        format!("{pointer}/groups"),
                        format!(
                            "{} group names for {} triangles: give one per triangle",
                            groups.len(),
                            triangles.len()
                        ),
                    ));
                }
                if let Some(i) = triangles
                    .iter()
                    .position(|t| t.iter().any(|&v| v >= vertices.len()))
                {
                    return Err(SpecError::new(
                        format!("{pointer}/triangles/{i}"),
                        format!("names a vertex beyond the {} given", vertices.len()),
                    ));
                }
                if let Some(i) = vertices
                    .iter()
                    .position(|p| p.iter().any(|c| !c.is_finite()))
                {
                    return Err(SpecError::new(
                        format!("{pointer}/vertices/{i}"),
                        "coordinates must be finite numbers",
                    ));
                }
                let mut names: Vec<String> = Vec::new();
                let group = groups
                    .iter()
                    .map(|g| match names.iter().position(|n| n == g) {
                        Some(i) => i,
                        None => {
                            names.push(g.clone());
                            names.len() - 1
                        }
                    })
                    .collect();
                Ok(GroupedSurface {
                    surface: Surface {
                        vertices: vertices.clone(),
                        triangles: triangles.clone(),
                    },
                    groups: names,
                    group,
                })
            }
        }
    }

    fn trace(&self, source: &TraceSource, pointer: &str) -> Result<MarkerTrace, SpecError> {
        match source {
            TraceSource::File { file } => {
                let path = self.file(file, pointer, "trace")?;
                let t = mammasim_io::trace::read_trace_file(&path)
                    .map_err(|e| SpecError::new(format!("{pointer}/file"), e.to_string()))?;
                Ok(MarkerTrace::from_io(&t))
            }
            TraceSource::Uploaded { id } => self.traces.get(id).cloned().ok_or_else(|| {
                SpecError::new(
                    format!("{pointer}/id"),
                    match self.base_dir {
                        Some(_) => {
                            "uploaded traces live in the service; give the command line a file"
                                .to_string()
                        }
                        None => format!("no uploaded trace with id '{id}'"),
                    },
                )
            }),
            TraceSource::Inline { inline } => Ok(MarkerTrace {
                times_s: inline.times_s.clone(),
                markers: inline.markers.clone(),
            }),
            TraceSource::Synthetic { .. } => Err(SpecError::new(
                format!("{pointer}/synthetic"),
                "internal: a synthetic trace is made when the job runs",
            )),
        }
    }
}
