//! The VTK cell types: which become tets, which become surface triangles, which are skipped,
//! and the volume cells the tet mesh cannot hold ([`classify`]).

/// How a VTK cell type maps onto the tet mesh.
pub(super) enum CellClass {
    /// Becomes a tet from its first 4 ids; needs exactly this many ids.
    Tet(usize),
    /// A triangle for the surface from its first 3 ids; needs exactly this many ids.
    Triangle(usize),
    /// Skipped; needs at least / exactly this many ids.
    Skip {
        min: usize,
        exact: bool,
    },
    /// A volume cell that cannot be represented.
    Volume(&'static str),
    Unknown,
}

pub(super) fn classify(t: i64) -> CellClass {
    use CellClass::*;
    let exact = |n| Skip {
        min: n,
        exact: true,
    };
    let at_least = |n| Skip {
        min: n,
        exact: false,
    };
    match t {
        10 => Tet(4),
        24 => Tet(10),
        5 => Triangle(3),
        22 => Triangle(6),
        0 => exact(0),
        1 => exact(1),
        2 => at_least(1),
        3 => exact(2),
        4 => at_least(2),
        6 | 7 => at_least(3),
        8 | 9 => exact(4),
        21 => exact(3),
        23 => exact(8),
        28 => exact(9),
        30 => at_least(6),
        34 => exact(7),
        35 => exact(4),
        36 => exact(6),
        68 | 75 => at_least(2),
        69 | 76 => at_least(3),
        70 | 77 => at_least(4),
        11 => Volume("voxel"),
        12 => Volume("hexahedron"),
        13 => Volume("wedge"),
        14 => Volume("pyramid"),
        15 => Volume("pentagonal prism"),
        16 => Volume("hexagonal prism"),
        25 => Volume("quadratic hexahedron"),
        26 => Volume("quadratic wedge"),
        27 => Volume("quadratic pyramid"),
        29 => Volume("triquadratic hexahedron"),
        31 => Volume("quadratic-linear wedge"),
        32 => Volume("biquadratic-quadratic wedge"),
        33 => Volume("biquadratic-quadratic hexahedron"),
        37 => Volume("triquadratic pyramid"),
        42 => Volume("polyhedron"),
        71 => Volume("Lagrange tetrahedron"),
        72 => Volume("Lagrange hexahedron"),
        73 => Volume("Lagrange wedge"),
        74 => Volume("Lagrange pyramid"),
        78 => Volume("Bezier tetrahedron"),
        79 => Volume("Bezier hexahedron"),
        80 => Volume("Bezier wedge"),
        81 => Volume("Bezier pyramid"),
        _ => Unknown,
    }
}
