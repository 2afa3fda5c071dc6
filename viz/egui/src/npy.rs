//! A small reader of NumPy `.npy` arrays, the members of a trace archive (docs/trace-format.md);
//! archive.rs reads them from the zip within its limits, header first.
//!
//! The format is a magic string, a version, a Python-dict text header (`descr`, `fortran_order`,
//! `shape`) and the raw data. The trace writer only produces little-endian, C-order, unpickled
//! arrays, so that is all this reads; anything else is an error naming what was found, never a
//! guess. Data is copied into typed vectors with explicit little-endian conversions.

use std::fmt;

/// An array as stored: its dtype string (`<i4`, `<f4`, `|u1`, ...), its shape and its raw bytes.
#[derive(Clone, Debug)]
pub struct RawArray {
    pub descr: String,
    pub shape: Vec<usize>,
    pub data: Vec<u8>,
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NpyError(pub String);

impl fmt::Display for NpyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

fn err<T>(message: impl Into<String>) -> Result<T, NpyError> {
    Err(NpyError(message.into()))
}

const MAGIC: &[u8] = b"\x93NUMPY";

/// Bytes per element of a dtype the trace uses; None for any other dtype.
pub fn item_size(descr: &str) -> Option<usize> {
    match descr {
        "|u1" | "<u1" | "|i1" | "<i1" | "|b1" => Some(1),
        "<i2" | "<u2" | "<f2" => Some(2),
        "<i4" | "<u4" | "<f4" => Some(4),
        "<i8" | "<u8" | "<f8" => Some(8),
        _ => None,
    }
}

/// The header length a `.npy` file's first 10 bytes announce (version 2 and 3 read two more
/// bytes from `rest`); the second value is how many bytes precede the header.
pub fn header_length(head: &[u8; 10], rest: &mut impl std::io::Read) -> Result<(usize, usize), NpyError> {
    if head[..6] != *MAGIC {
        return err("not a .npy array (bad magic)");
    }
    match head[6] {
        1 => Ok((u16::from_le_bytes([head[8], head[9]]) as usize, 10)),
        2 | 3 => {
            let mut more = [0u8; 2];
            rest.read_exact(&mut more).map_err(|_| NpyError("truncated .npy header".into()))?;
            Ok((u32::from_le_bytes([head[8], head[9], more[0], more[1]]) as usize, 12))
        }
        v => err(format!(".npy format version {v} is not supported")),
    }
}

/// The dtype and shape of a `.npy` text header (the Python dict literal after the length).
pub fn parse_header(bytes: &[u8]) -> Result<(String, Vec<usize>), NpyError> {
    let header = std::str::from_utf8(bytes).map_err(|_| NpyError("the .npy header is not text".into()))?;
    let descr = dict_value(header, "descr").ok_or_else(|| NpyError(format!("no descr in .npy header {header:?}")))?;
    let descr = descr.trim_matches(|c| c == '\'' || c == '"').to_string();
    let fortran = dict_value(header, "fortran_order").ok_or_else(|| NpyError("no fortran_order in .npy header".into()))?;
    if fortran != "False" {
        return err("Fortran-order .npy arrays are not supported (the trace writes C order)");
    }
    let shape_text = dict_value(header, "shape").ok_or_else(|| NpyError("no shape in .npy header".into()))?;
    let shape = parse_shape(shape_text)?;
    if item_size(&descr).is_none() {
        return err(format!("dtype {descr} is not supported (big-endian, object or unknown)"));
    }
    Ok((descr, shape))
}

/// Parse a whole `.npy` file held in memory.
pub fn parse(bytes: &[u8]) -> Result<RawArray, NpyError> {
    let Some(head) = bytes.get(..10).and_then(|h| <&[u8; 10]>::try_from(h).ok()) else {
        return err(if bytes.starts_with(&MAGIC[..bytes.len().min(6)]) && bytes.len() >= 6 { "truncated .npy header" } else { "not a .npy array (bad magic)" });
    };
    let mut rest = bytes.get(10..).unwrap_or(&[]);
    let (header_len, start) = header_length(head, &mut rest)?;
    let end = start.checked_add(header_len).filter(|&e| e <= bytes.len());
    let Some(end) = end else { return err("truncated .npy header") };
    let (descr, shape) = parse_header(&bytes[start..end])?;
    let size = item_size(&descr).unwrap_or(1);
    let count = shape.iter().try_fold(1usize, |acc, &d| acc.checked_mul(d));
    let needed = count.and_then(|c| c.checked_mul(size));
    let Some(needed) = needed else { return err("the .npy shape overflows") };
    let data = &bytes[end..];
    if data.len() < needed {
        return err(format!("truncated .npy data: {} of {needed} bytes", data.len()));
    }
    if data.len() > needed {
        return err(format!("{} bytes of trailing data after the .npy array", data.len() - needed));
    }
    Ok(RawArray { descr, shape, data: data.to_vec() })
}

/// The text of `key`'s value in a Python dict literal like `{'descr': '<i4', 'shape': (3, 2), }`.
fn dict_value<'a>(header: &'a str, key: &str) -> Option<&'a str> {
    let quoted = [format!("'{key}'"), format!("\"{key}\"")];
    let at = quoted.iter().find_map(|q| header.find(q.as_str()).map(|i| i + q.len()))?;
    let rest = header[at..].trim_start().strip_prefix(':')?.trim_start();
    let len = if rest.starts_with('(') {
        rest.find(')')? + 1
    } else if let Some(inner) = rest.strip_prefix('\'') {
        inner.find('\'')? + 2
    } else {
        rest.find([',', '}']).unwrap_or(rest.len())
    };
    Some(rest[..len].trim())
}

fn parse_shape(text: &str) -> Result<Vec<usize>, NpyError> {
    let inner = text.strip_prefix('(').and_then(|t| t.strip_suffix(')'));
    let Some(inner) = inner else { return err(format!("bad .npy shape {text:?}")) };
    inner
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<usize>().map_err(|_| NpyError(format!("bad .npy shape {text:?}"))))
        .collect()
}

impl RawArray {
    pub fn len(&self) -> usize {
        self.shape.iter().product()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn expect(&self, descr: &[&str]) -> Result<(), NpyError> {
        if descr.contains(&self.descr.as_str()) {
            Ok(())
        } else {
            err(format!("dtype is {}, expected {}", self.descr, descr.join(" or ")))
        }
    }

    pub fn to_i32(&self) -> Result<Vec<i32>, NpyError> {
        self.expect(&["<i4"])?;
        Ok(self.data.chunks_exact(4).map(|c| i32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect())
    }

    pub fn to_f32(&self) -> Result<Vec<f32>, NpyError> {
        self.expect(&["<f4"])?;
        Ok(self.data.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect())
    }

    pub fn to_i64(&self) -> Result<Vec<i64>, NpyError> {
        self.expect(&["<i8"])?;
        Ok(self.data.chunks_exact(8).map(|c| i64::from_le_bytes(c.try_into().unwrap_or([0; 8]))).collect())
    }

    pub fn to_u64(&self) -> Result<Vec<u64>, NpyError> {
        self.expect(&["<u8"])?;
        Ok(self.data.chunks_exact(8).map(|c| u64::from_le_bytes(c.try_into().unwrap_or([0; 8]))).collect())
    }

    pub fn to_u8(&self) -> Result<Vec<u8>, NpyError> {
        self.expect(&["|u1", "<u1"])?;
        Ok(self.data.clone())
    }

    /// Rows of three float32 (an (n, 3) array: boxes' lo or hi corners).
    pub fn to_vec3(&self) -> Result<Vec<[f32; 3]>, NpyError> {
        if self.shape.len() != 2 || self.shape[1] != 3 {
            return err(format!("shape is {:?}, expected (n, 3)", self.shape));
        }
        let flat = self.to_f32()?;
        Ok(flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn npy(header: &str, data: &[u8]) -> Vec<u8> {
        let mut h = header.to_string();
        while (10 + h.len() + 1) % 64 != 0 {
            h.push(' ');
        }
        h.push('\n');
        let mut out = MAGIC.to_vec();
        out.extend([1, 0]);
        out.extend((h.len() as u16).to_le_bytes());
        out.extend(h.as_bytes());
        out.extend(data);
        out
    }

    #[test]
    fn reads_a_numpy_header() {
        let data: Vec<u8> = [1i32, -2, 3].iter().flat_map(|v| v.to_le_bytes()).collect();
        let a = parse(&npy("{'descr': '<i4', 'fortran_order': False, 'shape': (3,), }", &data)).unwrap();
        assert_eq!(a.shape, vec![3]);
        assert_eq!(a.to_i32().unwrap(), vec![1, -2, 3]);
        assert!(a.to_f32().unwrap_err().0.contains("expected <f4"));
    }

    #[test]
    fn reads_two_dimensions_and_scalars() {
        let data: Vec<u8> = (0..6).flat_map(|v| (v as f32).to_le_bytes()).collect();
        let a = parse(&npy("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }", &data)).unwrap();
        assert_eq!(a.to_vec3().unwrap(), vec![[0.0, 1.0, 2.0], [3.0, 4.0, 5.0]]);
        let s = parse(&npy("{'descr': '<i8', 'fortran_order': False, 'shape': (), }", &7i64.to_le_bytes())).unwrap();
        assert_eq!(s.to_i64().unwrap(), vec![7]);
    }

    #[test]
    fn refuses_what_the_trace_never_writes() {
        let h = |d: &str, f: &str| format!("{{'descr': '{d}', 'fortran_order': {f}, 'shape': (1,), }}");
        assert!(parse(&npy(&h(">i4", "False"), &[0; 4])).unwrap_err().0.contains("not supported"));
        assert!(parse(&npy(&h("<i4", "True"), &[0; 4])).unwrap_err().0.contains("Fortran"));
        assert!(parse(&npy(&h("|O", "False"), &[0; 8])).unwrap_err().0.contains("not supported"));
        assert!(parse(&npy(&h("<i4", "False"), &[0; 3])).unwrap_err().0.contains("truncated"));
        assert!(parse(&npy(&h("<i4", "False"), &[0; 5])).unwrap_err().0.contains("trailing"));
        assert!(parse(b"PK\x03\x04garbage").unwrap_err().0.contains("bad magic"));
        let cut = npy(&h("<i4", "False"), &[0; 4]);
        assert!(parse(&cut[..20]).unwrap_err().0.contains("truncated"));
    }
}
