//! Bounds-checked reading of binary data (STL, PLY, VTK legacy binary, VTU) with errors that
//! name the byte offset, and the numeric scalar types these formats share.
//!
//! Every read checks the remaining length first, so truncated input at any offset is an
//! [`Error::Parse`], never a panic or an oversized allocation. Cost: O(1) per scalar.

use crate::error::{Error, Result};
use std::path::Path;

/// A numeric scalar type of a binary array (PLY property, VTK data type).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Scalar {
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

/// The `$t` (`$n` bytes) at the start of `$b`, big-endian when `$big`; the caller has checked
/// the length.
macro_rules! read_scalar {
    ($b:expr, $big:expr, $t:ty, $n:expr) => {{
        let a: [u8; $n] = $b[..$n].try_into().expect("length checked by caller");
        if $big {
            <$t>::from_be_bytes(a)
        } else {
            <$t>::from_le_bytes(a)
        }
    }};
}

impl Scalar {
    /// Size in bytes.
    pub fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::I64 | Scalar::U64 | Scalar::F64 => 8,
        }
    }

    pub fn is_float(self) -> bool {
        matches!(self, Scalar::F32 | Scalar::F64)
    }

    /// PLY type names (`char`, `uchar`, ..., `int8`, `float32`, ...).
    pub fn from_ply(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            // Not in the PLY spec but written by some tools.
            "int64" => Scalar::I64,
            "uint64" => Scalar::U64,
            _ => return None,
        })
    }

    /// VTK XML type names (`Int32`, `Float64`, ...).
    pub fn from_vtk_xml(name: &str) -> Option<Scalar> {
        Some(match name {
            "Int8" => Scalar::I8,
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

    /// VTK legacy type names (`int`, `double`, `vtktypeint64`, ...), case-insensitive.
    pub fn from_vtk_legacy(name: &str) -> Option<Scalar> {
        Some(match name.to_ascii_lowercase().as_str() {
            "char" | "signed_char" | "vtktypeint8" => Scalar::I8,
            "unsigned_char" | "bit" | "vtktypeuint8" => Scalar::U8,
            "short" | "vtktypeint16" => Scalar::I16,
            "unsigned_short" | "vtktypeuint16" => Scalar::U16,
            "int" | "vtktypeint32" | "vtkidtype" => Scalar::I32,
            "unsigned_int" | "vtktypeuint32" => Scalar::U32,
            "long" | "vtktypeint64" | "long_long" => Scalar::I64,
            "unsigned_long" | "vtktypeuint64" | "unsigned_long_long" => Scalar::U64,
            "float" | "vtktypefloat32" => Scalar::F32,
            "double" | "vtktypefloat64" => Scalar::F64,
            _ => return None,
        })
    }

    /// The scalar at the start of `b` (which holds at least `size()` bytes) as f64 (exact for
    /// every type but 64-bit integers beyond 2^53).
    #[inline]
    pub fn get_f64(self, b: &[u8], big: bool) -> f64 {
        macro_rules! rd {
            ($t:ty, $n:expr) => {
                read_scalar!(b, big, $t, $n)
            };
        }
        match self {
            Scalar::I8 => b[0] as i8 as f64,
            Scalar::U8 => b[0] as f64,
            Scalar::I16 => rd!(i16, 2) as f64,
            Scalar::U16 => rd!(u16, 2) as f64,
            Scalar::I32 => rd!(i32, 4) as f64,
            Scalar::U32 => rd!(u32, 4) as f64,
            Scalar::I64 => rd!(i64, 8) as f64,
            Scalar::U64 => rd!(u64, 8) as f64,
            Scalar::F32 => rd!(f32, 4) as f64,
            Scalar::F64 => rd!(f64, 8),
        }
    }

    /// The scalar at the start of `b` as an integer: `None` for a float that is not an exact
    /// integer, or a u64 beyond `i64::MAX`.
    #[inline]
    pub fn get_i64(self, b: &[u8], big: bool) -> Option<i64> {
        macro_rules! rd {
            ($t:ty, $n:expr) => {
                read_scalar!(b, big, $t, $n)
            };
        }
        match self {
            Scalar::I8 => Some(b[0] as i8 as i64),
            Scalar::U8 => Some(b[0] as i64),
            Scalar::I16 => Some(rd!(i16, 2) as i64),
            Scalar::U16 => Some(rd!(u16, 2) as i64),
            Scalar::I32 => Some(rd!(i32, 4) as i64),
            Scalar::U32 => Some(rd!(u32, 4) as i64),
            Scalar::I64 => Some(rd!(i64, 8)),
            Scalar::U64 => i64::try_from(rd!(u64, 8)).ok(),
            Scalar::F32 | Scalar::F64 => float_to_int(self.get_f64(b, big)),
        }
    }
}

/// An f64 that is an exact integer in i64 range, as i64.
#[inline]
pub(crate) fn float_to_int(x: f64) -> Option<i64> {
    if x.fract() == 0.0 && (-9.2e18..=9.2e18).contains(&x) {
        Some(x as i64)
    } else {
        None
    }
}

/// A read position in a byte buffer that names its file in errors.
pub(crate) struct Cursor<'a> {
    pub path: &'a Path,
    pub b: &'a [u8],
    pub pos: usize,
}

impl<'a> Cursor<'a> {
    pub fn new(path: &'a Path, b: &'a [u8], pos: usize) -> Self {
        Cursor { path, b, pos }
    }

    pub fn remaining(&self) -> usize {
        self.b.len().saturating_sub(self.pos)
    }

    /// An error at the current byte offset.
    pub fn err(&self, msg: impl Into<String>) -> Error {
        Error::parse(self.path, format!("byte {}", self.pos), msg)
    }

    /// The next `n` bytes; a "truncated" error naming `what` if fewer remain.
    #[inline]
    pub fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8]> {
        if self.remaining() < n {
            return Err(self.err(format!(
                "file truncated: {what} needs {n} bytes, only {} remain",
                self.remaining()
            )));
        }
        let s = &self.b[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    /// Check that `count` records of at least `min_bytes` each can fit the remaining bytes
    /// (before allocating for them).
    pub fn check_fits(&self, count: usize, min_bytes: usize, what: &str) -> Result<()> {
        let need = (count as u128) * (min_bytes as u128);
        if need > self.remaining() as u128 {
            return Err(self.err(format!(
                "header announces {count} {what} ({need} bytes at least) but only {} bytes remain \
                 (truncated file or bad header)",
                self.remaining()
            )));
        }
        Ok(())
    }

    #[inline]
    pub fn f64(&mut self, ty: Scalar, big: bool, what: &str) -> Result<f64> {
        let b = self.take(ty.size(), what)?;
        Ok(ty.get_f64(b, big))
    }

    #[inline]
    pub fn i64(&mut self, ty: Scalar, big: bool, what: &str) -> Result<i64> {
        let at = self.pos;
        let b = self.take(ty.size(), what)?;
        ty.get_i64(b, big).ok_or_else(|| {
            Error::parse(
                self.path,
                format!("byte {at}"),
                format!("{what}: {} is not an integer", ty.get_f64(b, big)),
            )
        })
    }
}
