//! The binary payloads of `.vtu` `DataArray`s: inline base64 (`format="binary"`) or appended
//! bytes (raw or base64), each block behind a byte-count header and optionally
//! zlib-compressed (see the `vtk` module docs for the layout).

use std::io::Read as _;

use super::scalar::{num, Num, Scalar};
use super::{Location, VtkErrorKind};
use crate::diagnostics::show;

/// Streaming base64 decoder over `b[pos..]`, skipping ASCII whitespace; each 4-character
/// group may end in its own padding.
pub(super) struct B64<'a> {
    b: &'a [u8],
    pos: usize,
    buf: [u8; 3],
    nbuf: usize,
    ibuf: usize,
}

impl<'a> B64<'a> {
    pub(super) fn new(b: &'a [u8], pos: usize) -> Self {
        B64 {
            b,
            pos,
            buf: [0; 3],
            nbuf: 0,
            ibuf: 0,
        }
    }
}

fn b64_value(c: u8) -> Option<u8> {
    match c {
        b'A'..=b'Z' => Some(c - b'A'),
        b'a'..=b'z' => Some(c - b'a' + 26),
        b'0'..=b'9' => Some(c - b'0' + 52),
        b'+' => Some(62),
        b'/' => Some(63),
        _ => None,
    }
}

impl B64<'_> {
    /// Decodes the next group into `buf`; false at the end of the base64 text.
    fn refill(&mut self) -> Result<bool, String> {
        let mut q = [0u8; 4];
        let mut n = 0;
        while n < 4 {
            match self.b.get(self.pos) {
                None => break,
                Some(c) if c.is_ascii_whitespace() => self.pos += 1,
                Some(&c) if c == b'=' || b64_value(c).is_some() => {
                    q[n] = c;
                    n += 1;
                    self.pos += 1;
                }
                Some(&c) => {
                    if n == 0 {
                        return Ok(false);
                    }
                    return Err(format!("invalid base64 character {}", show([c])));
                }
            }
        }
        if n == 0 {
            return Ok(false);
        }
        if n == 1 {
            return Err("truncated base64 group".into());
        }
        let v: Vec<Option<u8>> = q[..n].iter().map(|&c| b64_value(c)).collect();
        let (a, bb) = match (v[0], v[1]) {
            (Some(a), Some(bb)) => (a, bb),
            _ => return Err("misplaced base64 padding".into()),
        };
        let c = if n > 2 { v[2] } else { None };
        let d = if n > 3 { v[3] } else { None };
        if n > 2 && c.is_none() && (n < 4 || q[3] != b'=') {
            return Err("misplaced base64 padding".into());
        }
        self.buf[0] = (a << 2) | (bb >> 4);
        self.nbuf = 1;
        if let Some(c) = c {
            self.buf[1] = (bb << 4) | (c >> 2);
            self.nbuf = 2;
            if let Some(d) = d {
                self.buf[2] = (c << 6) | d;
                self.nbuf = 3;
            }
        } else if n > 3 && d.is_some() {
            return Err("misplaced base64 padding".into());
        }
        self.ibuf = 0;
        Ok(true)
    }
}

/// Where array bytes come from.
pub(super) enum Src<'a> {
    Raw { b: &'a [u8], pos: usize },
    B64(B64<'a>),
}

impl Src<'_> {
    pub(super) fn take(&mut self, n: usize) -> Result<Vec<u8>, String> {
        match self {
            Src::Raw { b, pos } => {
                let avail = b.len() - (*pos).min(b.len());
                if n > avail {
                    return Err(format!("needs {n} bytes, only {avail} left"));
                }
                let out = b[*pos..*pos + n].to_vec();
                *pos += n;
                Ok(out)
            }
            Src::B64(d) => {
                let avail = (d.b.len() - d.pos.min(d.b.len())) / 4 * 3 + 3 + (d.nbuf - d.ibuf);
                if n > avail {
                    return Err(format!(
                        "needs {n} bytes, at most {avail} left in the base64 text"
                    ));
                }
                let mut out = Vec::with_capacity(n);
                while out.len() < n {
                    if d.ibuf == d.nbuf && !d.refill()? {
                        return Err(format!("base64 text ends after {} of {n} bytes", out.len()));
                    }
                    let k = (d.nbuf - d.ibuf).min(n - out.len());
                    out.extend_from_slice(&d.buf[d.ibuf..d.ibuf + k]);
                    d.ibuf += k;
                }
                Ok(out)
            }
        }
    }
}

/// How a document lays out its binary blocks (`VTKFile` attributes `header_type`, `byte_order`
/// and `compressor`).
pub(super) struct BlockFormat {
    /// Bytes of each header integer: 4 (`UInt32`) or 8 (`UInt64`).
    pub header: usize,
    pub big_endian: bool,
    /// zlib-compressed (`vtkZLibDataCompressor`).
    pub compressed: bool,
}

/// Maximum zlib expansion ratio (deflate's theoretical limit is about 1032:1).
const MAX_INFLATE_RATIO: usize = 1100;

impl BlockFormat {
    fn uint(&self, bytes: &[u8]) -> usize {
        let v = match num(
            bytes,
            if self.header == 4 {
                Scalar::U32
            } else {
                Scalar::U64
            },
            self.big_endian,
        ) {
            Num::U(v) => v,
            _ => 0,
        };
        usize::try_from(v).unwrap_or(usize::MAX)
    }

    /// Reads one binary block (header + data, possibly compressed) of `expected` bytes.
    pub(super) fn read(
        &self,
        src: &mut Src,
        expected: usize,
        at: Location,
        what: &str,
    ) -> Result<Vec<u8>, VtkErrorKind> {
        let dec = |detail: String| VtkErrorKind::Decode {
            at,
            what: what.to_owned(),
            detail,
        };
        let hs = self.header;
        if !self.compressed {
            let n = self.uint(&src.take(hs).map_err(&dec)?);
            if n != expected {
                return Err(VtkErrorKind::Count {
                    at,
                    what: format!("{what} byte count in the binary header"),
                    expected,
                    found: n,
                });
            }
            return src.take(n).map_err(dec);
        }
        let nblocks = self.uint(&src.take(hs).map_err(&dec)?);
        let block_size = self.uint(&src.take(hs).map_err(&dec)?);
        let last_size = self.uint(&src.take(hs).map_err(&dec)?);
        let total = if nblocks == 0 {
            Some(0)
        } else {
            let last = if last_size == 0 {
                block_size
            } else {
                last_size
            };
            block_size
                .checked_mul(nblocks - 1)
                .and_then(|t| t.checked_add(last))
        };
        if last_size > block_size {
            return Err(dec(format!(
                "last block size {last_size} exceeds the block size {block_size}"
            )));
        }
        if total != Some(expected) {
            return Err(VtkErrorKind::Count {
                at,
                what: format!("{what} uncompressed byte count in the compression header"),
                expected,
                found: total.unwrap_or(usize::MAX),
            });
        }
        let sizes_bytes = nblocks
            .checked_mul(hs)
            .ok_or_else(|| dec(format!("{nblocks} blocks")))?;
        let sizes = src.take(sizes_bytes).map_err(&dec)?;
        // `expected` comes from the file's counts: do not trust it for the allocation.
        let mut out = Vec::with_capacity(expected.min(1 << 20));
        for (i, c) in sizes.chunks_exact(hs).enumerate() {
            let csize = self.uint(c);
            let want = if i + 1 == nblocks && last_size != 0 {
                last_size
            } else {
                block_size
            };
            if want > csize.saturating_mul(MAX_INFLATE_RATIO).saturating_add(64) {
                return Err(dec(format!(
                    "block {i}: {csize} compressed bytes cannot inflate to {want}"
                )));
            }
            let data = src.take(csize).map_err(&dec)?;
            let before = out.len();
            flate2::read::ZlibDecoder::new(data.as_slice())
                .take(want as u64 + 1)
                .read_to_end(&mut out)
                .map_err(|e| dec(format!("zlib block {i}: {e}")))?;
            if out.len() - before != want {
                return Err(dec(format!(
                    "zlib block {i} inflates to {} bytes, expected {want}",
                    out.len() - before
                )));
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_groups_with_inner_padding() {
        // "ab" encoded alone ("YWI=") followed by "cd" ("Y2Q=").
        let text = b"YWI= Y2Q=";
        let mut s = Src::B64(B64::new(text, 0));
        assert_eq!(s.take(4).unwrap(), b"abcd");
        assert!(s.take(1).is_err());
    }
}
