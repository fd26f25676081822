//! The numeric element types of both VTK formats ([`Scalar`]), and the decoding of values:
//! packed binary ones of those types, and ASCII tokens.

use std::str::FromStr;

use super::{Location, VtkErrorKind};

/// An ASCII token as a `T`, `None` when it is not one.
pub(super) fn parse_ascii<T: FromStr>(tok: &[u8]) -> Option<T> {
    std::str::from_utf8(tok).ok()?.parse().ok()
}

/// A numeric element type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    I64,
    U64,
    F32,
    F64,
}

impl Scalar {
    pub(super) fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::I64 | Scalar::U64 | Scalar::F64 => 8,
        }
    }

    pub(super) fn is_int(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }

    /// XML `type=` names.
    pub(super) fn from_vtu(name: &str) -> Option<Scalar> {
        Some(match name {
            "Int8" | "Char" => Scalar::I8,
            "UInt8" => Scalar::U8,
            "Int16" => Scalar::I16,
            "UInt16" => Scalar::U16,
            "Int32" => Scalar::I32,
            "UInt32" => Scalar::U32,
            "Int64" => Scalar::I64,
            "UInt64" => Scalar::U64,
            "Float32" => Scalar::F32,
            "Float64" => Scalar::F64,
            _ => return None,
        })
    }

    /// Legacy type names (lower-cased); `bit` is handled by the caller.
    pub(super) fn from_legacy(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "signed_char" | "vtktypeint8" => Scalar::I8,
            "unsigned_char" | "vtktypeuint8" => Scalar::U8,
            "short" | "vtktypeint16" => Scalar::I16,
            "unsigned_short" | "vtktypeuint16" => Scalar::U16,
            "int" | "vtktypeint32" => Scalar::I32,
            "unsigned_int" | "vtktypeuint32" => Scalar::U32,
            "long" | "vtktypeint64" | "vtkidtype" | "long_long" => Scalar::I64,
            "unsigned_long" | "vtktypeuint64" | "unsigned_long_long" => Scalar::U64,
            "float" | "vtktypefloat32" => Scalar::F32,
            "double" | "vtktypefloat64" => Scalar::F64,
            _ => return None,
        })
    }
}

/// One decoded binary element.
pub(super) enum Num {
    I(i64),
    U(u64),
    F(f64),
}

pub(super) fn num(c: &[u8], ty: Scalar, big_endian: bool) -> Num {
    let mut b = [0u8; 8];
    let n = ty.size().min(c.len());
    b[..n].copy_from_slice(&c[..n]);
    if big_endian {
        b[..n].reverse();
    }
    // `b[..n]` is now little-endian.
    match ty {
        Scalar::I8 => Num::I(b[0] as i8 as i64),
        Scalar::U8 => Num::U(b[0] as u64),
        Scalar::I16 => Num::I(i16::from_le_bytes([b[0], b[1]]) as i64),
        Scalar::U16 => Num::U(u16::from_le_bytes([b[0], b[1]]) as u64),
        Scalar::I32 => Num::I(i32::from_le_bytes([b[0], b[1], b[2], b[3]]) as i64),
        Scalar::U32 => Num::U(u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as u64),
        Scalar::I64 => Num::I(i64::from_le_bytes(b)),
        Scalar::U64 => Num::U(u64::from_le_bytes(b)),
        Scalar::F32 => Num::F(f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64),
        Scalar::F64 => Num::F(f64::from_le_bytes(b)),
    }
}

/// Decodes packed binary integers; `at` locates the array for errors.
pub(super) fn decode_ints(
    bytes: &[u8],
    ty: Scalar,
    big_endian: bool,
    at: impl Fn() -> Location,
    what: &str,
) -> Result<Vec<i64>, VtkErrorKind> {
    let mut out = Vec::with_capacity(bytes.len() / ty.size());
    for c in bytes.chunks_exact(ty.size()) {
        match num(c, ty, big_endian) {
            Num::I(v) => out.push(v),
            Num::U(v) => out.push(i64::try_from(v).map_err(|_| VtkErrorKind::Syntax {
                at: at(),
                expected: format!("{what}: integers below 2^63"),
                found: v.to_string(),
            })?),
            Num::F(_) => {
                return Err(VtkErrorKind::Syntax {
                    at: at(),
                    expected: format!("{what}: an integer type"),
                    found: format!("{ty:?}"),
                })
            }
        }
    }
    Ok(out)
}

pub(super) fn decode_floats(bytes: &[u8], ty: Scalar, big_endian: bool) -> Vec<f64> {
    bytes
        .chunks_exact(ty.size())
        .map(|c| match num(c, ty, big_endian) {
            Num::I(v) => v as f64,
            Num::U(v) => v as f64,
            Num::F(v) => v,
        })
        .collect()
}
