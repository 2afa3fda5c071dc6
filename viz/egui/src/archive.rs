//! The reading boundary for archives (a zip of `.npy` members plus `meta.json`, written by
//! reference/io/archive.py): declared limits, checked before anything a file claims is allocated
//! and enforced while inflating, each named in its error with the environment variable that raises
//! it. The limits, their names and their defaults are reference/io/limits.py's (docs/limits.md),
//! generated into schema.rs by `make schemas`:
//!
//!   PLOC_MAX_PRIMITIVES       primitives of the traced scene (meta.json `primitives`)
//!   PLOC_MAX_ARCHIVE_MEMBERS  members of the zip, counted from its end record before the directory
//!                             is parsed (a lying zip64 record cannot make the reader allocate)
//!   PLOC_MAX_INFLATED_BYTES   bytes all members inflate to together (also each array's declared size)
//!   PLOC_MAX_META_BYTES       bytes of meta.json, inflating at most one byte more
//!   PLOC_MAX_NESTING_DEPTH    nesting of meta.json, measured on the bytes before parsing
//!   NPY_MAX_HEADER_BYTES      bytes of a `.npy` text header (numpy's own cap, not settable)
//!   PLOC_MAX_RATIO            inflated / compressed bytes of one member (deflate itself never
//!                             passes about 1032:1, so only a forged size or a bomb trips it)
//!
//! A member is inflated into a buffer of its declared size and not one byte more, then read to its
//! end so the zip reader checks its CRC. Members are exactly meta.json and the declared arrays,
//! stored or deflated, never encrypted, never twice.

use std::collections::BTreeMap;
use std::io::{Read, Seek, SeekFrom};

use serde_json::Value;

use crate::npy::{self, RawArray};

// The limits, their names, defaults and units: reference/io/limits.py, through the generated schema.rs.
pub use crate::schema::{
    Limit, MAX_ARCHIVE_MEMBERS, MAX_INFLATED_BYTES, MAX_META_BYTES, MAX_NESTING_DEPTH, MAX_PRIMITIVES, MAX_RATIO,
    NPY_MAX_HEADER_BYTES, RATIO_FLOOR,
};
/// serde_json's own recursion cap: deeper JSON is refused even where $PLOC_MAX_NESTING_DEPTH is
/// raised above it (MAX_NESTING_DEPTH's default is this depth, so by default both readers agree).
pub const JSON_PARSER_DEPTH: u64 = 127;
/// The dtypes an archive may hold: little-endian numbers a reader without numpy can decode.
pub const ARCHIVE_DTYPES: [&str; 11] = ["|u1", "|i1", "|b1", "<u2", "<i2", "<u4", "<i4", "<u8", "<i8", "<f4", "<f8"];

impl Limit {
    /// The limit in force: $NAME if it is a positive integer, else the default.
    pub fn value(&self) -> Result<u64, String> {
        match std::env::var(self.name) {
            Ok(text) if !text.trim().is_empty() => {
                let t = text.trim().replace('_', "");
                let v = t.parse::<u64>().ok().or_else(|| t.parse::<f64>().ok().filter(|v| v.is_finite() && *v >= 1.0).map(|v| v as u64));
                match v {
                    Some(v) if v >= 1 => Ok(v),
                    _ => Err(format!("${}={text:?} is not a positive integer", self.name)),
                }
            }
            _ => Ok(self.default),
        }
    }

    /// An error naming the amount and this limit when `amount` exceeds it.
    pub fn check(&self, amount: u64, what: &str) -> Result<(), String> {
        let limit = self.value()?;
        if amount > limit {
            return Err(format!("{what} {amount} exceeds the limit of {limit} {} (set ${} to allow more)", self.unit, self.name));
        }
        Ok(())
    }
}

/// An archive read within the limits: its meta.json and its arrays by name.
pub struct Archive {
    pub meta: Value,
    pub arrays: BTreeMap<String, RawArray>,
}

/// Entries the end-of-central-directory record declares (zip64 included), read before any parser
/// of the directory allocates for them.
pub fn member_count<R: Read + Seek>(r: &mut R) -> Result<u64, String> {
    let len = r.seek(SeekFrom::End(0)).map_err(|e| format!("cannot read: {e}"))?;
    let tail_len = len.min(22 + 65_535);
    let mut tail = vec![0u8; tail_len as usize];
    r.seek(SeekFrom::Start(len - tail_len)).and_then(|_| r.read_exact(&mut tail)).map_err(|e| format!("cannot read: {e}"))?;
    let at = (0..tail.len().saturating_sub(21)).rev().find(|&i| tail[i..i + 4] == [0x50, 0x4b, 0x05, 0x06]);
    let Some(at) = at else { return Err("not a readable zip (no end-of-central-directory record)".into()) };
    let entries = u16::from_le_bytes([tail[at + 10], tail[at + 11]]) as u64;
    if entries != 0xFFFF {
        return Ok(entries);
    }
    // zip64: the locator sits just before the end record and points at the zip64 end record.
    let locator = at.checked_sub(20).filter(|&l| tail[l..l + 4] == [0x50, 0x4b, 0x06, 0x07]);
    let Some(l) = locator else { return Ok(entries) };
    let offset = u64::from_le_bytes(tail[l + 8..l + 16].try_into().unwrap_or([0; 8]));
    let mut record = [0u8; 40];
    r.seek(SeekFrom::Start(offset)).and_then(|_| r.read_exact(&mut record)).map_err(|_| "not a readable zip (bad zip64 end record)".to_string())?;
    if record[..4] != [0x50, 0x4b, 0x06, 0x06] {
        return Err("not a readable zip (bad zip64 end record)".into());
    }
    Ok(u64::from_le_bytes(record[32..40].try_into().unwrap_or([0; 8])))
}

/// The deepest nesting of arrays and objects in JSON text, scanned without parsing (strings and
/// their escapes skipped), so a deeply nested document is refused before a parser recurses.
pub fn json_depth(bytes: &[u8]) -> u64 {
    let (mut depth, mut deepest, mut in_string, mut escaped) = (0u64, 0u64, false, false);
    for &b in bytes {
        if in_string {
            match (escaped, b) {
                (true, _) => escaped = false,
                (false, b'\\') => escaped = true,
                (false, b'"') => in_string = false,
                _ => {}
            }
            continue;
        }
        match b {
            b'"' => in_string = true,
            b'[' | b'{' => {
                depth += 1;
                deepest = deepest.max(depth);
            }
            b']' | b'}' => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    deepest
}

/// Parse meta.json's bytes within MAX_NESTING_DEPTH; it must be a JSON object.
pub fn parse_meta(bytes: &[u8]) -> Result<Value, String> {
    let depth = json_depth(bytes);
    MAX_NESTING_DEPTH.check(depth, "meta.json: JSON nesting depth")?;
    if depth > JSON_PARSER_DEPTH {
        return Err(format!("meta.json: JSON nesting depth {depth} exceeds the {JSON_PARSER_DEPTH} levels the debugger's JSON parser reads"));
    }
    let text = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes);
    let meta: Value = serde_json::from_slice(text).map_err(|e| format!("meta.json: not valid JSON ({e})"))?;
    if !meta.is_object() {
        let kind = match &meta {
            Value::Null => "null",
            Value::Bool(_) => "boolean",
            Value::Number(_) => "number",
            Value::String(_) => "string",
            Value::Array(_) => "list",
            Value::Object(_) => "object",
        };
        return Err(format!("meta.json is a {kind}, not an object"));
    }
    Ok(meta)
}

/// meta["arrays"] checked: name -> (dtype, shape, data bytes), the bytes summed against the limit.
fn declared(meta: &Value) -> Result<BTreeMap<String, (String, Vec<usize>, u64)>, String> {
    let listed = meta.get("arrays").and_then(Value::as_object).ok_or("meta.json 'arrays' is not an object")?;
    MAX_ARCHIVE_MEMBERS.check(listed.len() as u64 + 1, "member count")?;
    let mut out = BTreeMap::new();
    let mut total = 0u64;
    for (name, spec) in listed {
        let bad = || format!("meta.json entry for array {name:?} is not [dtype, shape]");
        let pair = spec.as_array().filter(|p| p.len() == 2).ok_or_else(bad)?;
        let dtype = pair[0].as_str().ok_or_else(bad)?;
        let dims = pair[1].as_array().ok_or_else(bad)?;
        if !ARCHIVE_DTYPES.contains(&dtype) {
            return Err(format!("array {name} has dtype {dtype:?}; an archive holds only {}", ARCHIVE_DTYPES.join(", ")));
        }
        let shape: Option<Vec<usize>> = dims.iter().map(|d| d.as_u64().and_then(|d| usize::try_from(d).ok())).collect();
        let shape = shape.filter(|s| s.len() <= 8).ok_or_else(|| format!("array {name} has a bad shape {} (at most 8 non-negative integers)", pair[1]))?;
        let item = npy::item_size(dtype).unwrap_or(1) as u64;
        let nbytes = shape.iter().try_fold(item, |acc, &d| acc.checked_mul(d as u64)).unwrap_or(u64::MAX);
        total = total.saturating_add(nbytes);
        MAX_INFLATED_BYTES.check(total, "declared array bytes")?;
        out.insert(name.clone(), (dtype.to_string(), shape, nbytes));
    }
    Ok(out)
}

/// Read an archive of format `fmt` from `r` within the limits. Errors are one line, without the
/// file name (the caller adds it); "truncated or corrupt" marks damage below the archive's schema.
pub fn read<R: Read + Seek>(mut r: R, fmt: &str, max_version: i64) -> Result<Archive, String> {
    let corrupt = |what: String| format!("truncated or corrupt {fmt} file ({what})");
    MAX_ARCHIVE_MEMBERS.check(member_count(&mut r).map_err(corrupt)?, "member count")?;
    r.seek(SeekFrom::Start(0)).map_err(|e| corrupt(e.to_string()))?;
    let mut zip = zip::ZipArchive::new(r).map_err(|e| corrupt(format!("not a readable zip: {e}")))?;
    MAX_ARCHIVE_MEMBERS.check(zip.len() as u64, "member count")?;
    if zip.has_duplicate_names() {
        return Err("a member appears twice in the zip directory".into());
    }
    let mut by_name: BTreeMap<String, usize> = BTreeMap::new();
    for i in 0..zip.len() {
        let entry = zip.by_index_raw(i).map_err(|e| corrupt(format!("member {i}: {e}")))?;
        let name = entry.name().map_err(|e| corrupt(format!("member {i}: {e}")))?.to_string();
        if entry.encrypted() {
            return Err(format!("member {name} is encrypted"));
        }
        if !matches!(entry.compression(), zip::CompressionMethod::Stored | zip::CompressionMethod::Deflated) {
            return Err(format!("member {name} uses zip compression {:?}; only stored and deflated are read", entry.compression()));
        }
        if by_name.insert(name.clone(), i).is_some() {
            return Err(format!("member {name} appears twice"));
        }
    }
    let total_limit = MAX_INFLATED_BYTES.value()?;
    let mut inflated = 0u64;

    let meta_index = *by_name.get("meta.json").ok_or_else(|| format!("not a {fmt} file (no meta.json member)"))?;
    let meta_limit = MAX_META_BYTES.value()?;
    let meta_bytes = {
        let entry = zip.by_index(meta_index).map_err(|e| corrupt(format!("meta.json: {e}")))?;
        MAX_META_BYTES.check(entry.size(), "meta.json size")?;
        check_ratio("meta.json", entry.size(), entry.compressed_size())?;
        let mut out = Vec::with_capacity(entry.size().min(meta_limit) as usize);
        let mut limited = entry.take(meta_limit + 1);
        limited.read_to_end(&mut out).map_err(|e| corrupt(format!("meta.json: {e}")))?;
        if out.len() as u64 > meta_limit {
            return Err(format!("member meta.json inflates past the limit of {meta_limit} bytes (set ${} to allow more)", MAX_META_BYTES.name));
        }
        out
    };
    inflated += meta_bytes.len() as u64;
    let meta = parse_meta(&meta_bytes)?;
    if meta.get("format").and_then(Value::as_str) != Some(fmt) {
        let got = meta.get("format").map_or_else(|| "None".to_string(), crate::trace::python_repr);
        return Err(format!("not a {fmt} file (format is {got})"));
    }
    match meta.get("version") {
        Some(Value::Number(v)) if v.as_i64().is_some_and(|v| v >= 1) => {
            let v = v.as_i64().unwrap_or(0);
            if v > max_version {
                return Err(format!("{fmt} version {v} is newer than this debugger reads (up to {max_version}); upgrade ploc-lab"));
            }
        }
        other => return Err(format!("{fmt} version {} is not a positive integer", crate::trace::python_repr(other.unwrap_or(&Value::Null)))),
    }
    let decl = declared(&meta)?;
    let expected: Vec<String> = std::iter::once("meta.json".to_string()).chain(decl.keys().map(|n| format!("{n}.npy"))).collect();
    if let Some(extra) = by_name.keys().find(|n| !expected.contains(n)) {
        return Err(format!("member {extra} is not declared in meta.json"));
    }
    if let Some(missing) = expected.iter().find(|n| !by_name.contains_key(*n)) {
        return Err(corrupt(format!("member {missing} declared in meta.json is missing")));
    }

    let mut arrays = BTreeMap::new();
    for (name, (dtype, shape, nbytes)) in decl {
        let member = format!("{name}.npy");
        let entry = zip.by_index(by_name[&member]).map_err(|e| corrupt(format!("{member}: {e}")))?;
        let size = entry.size();
        if size < nbytes || size > nbytes + NPY_MAX_HEADER_BYTES as u64 + 16 {
            return Err(format!("member {member} claims {size} bytes for {dtype}{shape:?} ({nbytes} data bytes)"));
        }
        check_ratio(&member, size, entry.compressed_size())?;
        inflated = inflated.saturating_add(size);
        MAX_INFLATED_BYTES.check(inflated, "inflated bytes")?;
        let array = read_npy_member(entry, &dtype, &shape, nbytes, total_limit).map_err(|e| {
            if e.starts_with("bad .npy") || e.contains("header says") { format!("member {member}: {e}") } else { corrupt(format!("{member}: {e}")) }
        })?;
        arrays.insert(name, array);
    }
    Ok(Archive { meta, arrays })
}

fn check_ratio(member: &str, size: u64, compressed: u64) -> Result<(), String> {
    if size <= RATIO_FLOOR {
        return Ok(());
    }
    let ratio = size / compressed.max(1);
    MAX_RATIO.check(ratio, &format!("member {member}: compression ratio"))
}

/// Inflate one `.npy` member into an array of its declared size: the header first (at most
/// NPY_MAX_HEADER_BYTES), checked against meta.json, then exactly `nbytes` of data, then the end.
fn read_npy_member(mut f: impl Read, dtype: &str, shape: &[usize], nbytes: u64, total_limit: u64) -> Result<RawArray, String> {
    let mut head = [0u8; 10];
    f.read_exact(&mut head).map_err(|e| format!("bad .npy header ({e})"))?;
    let (header_len, extra) = npy::header_length(&head, &mut f).map_err(|e| format!("bad .npy header ({e})"))?;
    if header_len > NPY_MAX_HEADER_BYTES {
        return Err(format!("bad .npy header (its {header_len} bytes exceed the {NPY_MAX_HEADER_BYTES} a .npy header may have)"));
    }
    let mut header = vec![0u8; header_len];
    f.read_exact(&mut header).map_err(|e| format!("bad .npy header ({e})"))?;
    let _ = extra;
    let (descr, got_shape) = npy::parse_header(&header).map_err(|e| format!("bad .npy header ({e})"))?;
    if descr != dtype || got_shape != shape {
        return Err(format!("the .npy header says {descr}{got_shape:?}, meta.json says {dtype}{shape:?}"));
    }
    if nbytes > total_limit {
        return Err(format!("{nbytes} data bytes exceed the limit of {total_limit} bytes (set ${} to allow more)", MAX_INFLATED_BYTES.name));
    }
    let mut data = vec![0u8; nbytes as usize];
    f.read_exact(&mut data).map_err(|e| format!("truncated: fewer than the {nbytes} data bytes its header declares ({e})"))?;
    let mut one = [0u8; 1];
    // Reading to the end makes the zip reader check the member's CRC.
    match f.read(&mut one) {
        Ok(0) => {}
        Ok(_) => return Err(format!("longer than its header declares ({dtype}{shape:?})")),
        Err(e) => return Err(e.to_string()),
    }
    Ok(RawArray { descr, shape: got_shape, data })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_depth_skips_strings() {
        assert_eq!(json_depth(br#"{"a": [1, {"b": "[[[["}]}"#), 3);
        assert_eq!(json_depth(br#""\"[""#), 0);
        assert_eq!(json_depth(b"[[[]]]"), 3);
    }

    #[test]
    fn limits_read_the_environment_names() {
        assert_eq!(MAX_ARCHIVE_MEMBERS.check(128, "member count"), Ok(()));
        assert_eq!(
            MAX_ARCHIVE_MEMBERS.check(129, "member count"),
            Err("member count 129 exceeds the limit of 128 members (set $PLOC_MAX_ARCHIVE_MEMBERS to allow more)".into())
        );
        let odd = Limit { name: "PLOC_TEST_LIMIT_THAT_IS_NOT_SET", default: 7, unit: "things" };
        assert_eq!(odd.value(), Ok(7));
    }

    #[test]
    fn meta_must_be_a_shallow_object() {
        for (text, want) in [("[]", "meta.json is a list, not an object"), ("null", "meta.json is a null"), ("\"x\"", "meta.json is a string")] {
            assert!(parse_meta(text.as_bytes()).unwrap_err().starts_with(want), "{text}");
        }
        let deep = format!("{}{}", "[".repeat(300), "]".repeat(300));
        let e = parse_meta(deep.as_bytes()).unwrap_err();
        assert!(e.contains("JSON nesting depth 300 exceeds the limit of 127 levels (set $PLOC_MAX_NESTING_DEPTH"), "{e}");
        assert!(parse_meta(b"{\"a\": ").unwrap_err().starts_with("meta.json: not valid JSON"));
    }
}
