//! NumPy demonstrations: `.npy` (one demonstration) and `.npz` (one
//! demonstration per array), read and written with the `npyz` crate; the
//! `.npz` archive itself goes through the `zip` crate.
//!
//! An array is one demonstration: 2-D, `T` steps × `d` columns, `float64`
//! or `float32`, in C or Fortran order. Its columns are named `x0 ..
//! x{d-1}`; it carries no actions. An `.npz` gives its arrays in the order
//! they are stored in the archive (the order of `np.load(f).files`, which is
//! the order they were passed to `np.savez`), each named by its key: its
//! source is `file.npz[key]`.
use std::io::{Cursor, Read, Seek, Write};
use std::path::Path;

use npyz::{DType, NpyFile, Order, TypeChar, WriterBuilder};

use crate::demo::{Demonstration, Trajectory};
use crate::error::{Error, Result};
use crate::io::atomic_write;

/// The default column names of a `d`-column array: `x0 .. x{d-1}`.
pub fn default_columns(d: usize) -> Vec<String> {
    (0..d).map(|i| format!("x{i}")).collect()
}

fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|n| n.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Check the shape of an array meant as one demonstration: 2-D, at least
/// one row and one column. The error says what is wrong (without a source).
pub fn check_demo_shape(shape: &[usize]) -> std::result::Result<(usize, usize), String> {
    match *shape {
        [t, d] if t > 0 && d > 0 => Ok((t, d)),
        [0, _] => Err(format!(
            "empty demonstration: the array has no rows (shape {})",
            shape_text(shape)
        )),
        [_, _] => Err(format!(
            "the array has no columns (shape {})",
            shape_text(shape)
        )),
        _ => Err(format!(
            "expected a 2-D array (steps × columns), found a {}-D array of shape {}",
            shape.len(),
            shape_text(shape)
        )),
    }
}

/// One demonstration from an array of `shape` (`T × d`) holding `data` in
/// row-major (C) order, with columns `x0 .. x{d-1}`. Rejects, with one line
/// naming `source`: a rank other than 2, no rows or no columns, a length that
/// does not match the shape, and a non-finite value (naming its row and
/// column, both 0-based as in NumPy).
pub fn demo_from_array(source: &str, shape: &[usize], data: Vec<f64>) -> Result<Trajectory> {
    let (t, d) = check_demo_shape(shape).map_err(|m| Error::input(source, m))?;
    if t.checked_mul(d) != Some(data.len()) {
        return Err(Error::input(
            source,
            format!(
                "{} values do not fill an array of shape {}",
                data.len(),
                shape_text(shape)
            ),
        ));
    }
    if let Some(i) = data.iter().position(|v| !v.is_finite()) {
        return Err(Error::input(
            source,
            format!(
                "row {}, column {} (`x{}`): value {} is not finite",
                i / d,
                i % d,
                i % d,
                data[i]
            ),
        ));
    }
    let t = Trajectory::new(default_columns(d), data, None)
        .map_err(|e| Error::input(source, e.to_string()))?;
    Ok(t.with_source(source))
}

/// Longest `.npy` header accepted, in bytes: NumPy's own default
/// `max_header_size` (headers are a short dictionary literal; NumPy refuses
/// longer ones for the same reason, the cost of parsing them).
pub const MAX_NPY_HEADER_BYTES: usize = 10_000;

/// Deepest bracket nesting accepted in a `.npy` header. A plain array's
/// header nests two deep (`{'shape': (..)}`), a structured dtype's three or
/// four; the header parser backtracks exponentially in the depth (found by
/// the `demo_binary` fuzz target: 107 nested `{` in a 366-byte file took
/// longer than 10 s).
pub const MAX_NPY_HEADER_DEPTH: usize = 8;

/// Refuse a header before the reader sees it when it claims more bytes than
/// the file holds (the reader would allocate a buffer of that size), is
/// longer than [`MAX_NPY_HEADER_BYTES`], or nests brackets deeper than
/// [`MAX_NPY_HEADER_DEPTH`] outside quoted strings. The header length is the
/// little-endian `u16` (format 1) or `u32` (formats 2 and 3) after the
/// 6-byte magic string and the 2-byte version.
fn check_header(bytes: &[u8], source: &str) -> Result<()> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Ok(()); // the reader's own error says what is wrong
    }
    let (len, prefix) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        _ if bytes.len() >= 12 => (
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
            12,
        ),
        _ => return Ok(()),
    };
    if len > bytes.len() - prefix {
        return Err(Error::input(
            source,
            format!(
                "not a valid .npy file: its header claims {len} bytes, but only {} follow",
                bytes.len() - prefix
            ),
        ));
    }
    if len > MAX_NPY_HEADER_BYTES {
        return Err(Error::input(
            source,
            format!(
                "not a valid .npy file: its header is {len} bytes, more than the {MAX_NPY_HEADER_BYTES} accepted"
            ),
        ));
    }
    let mut depth = 0usize;
    let mut quote: Option<u8> = None;
    for &b in &bytes[prefix..prefix + len] {
        match (quote, b) {
            (Some(q), _) if b == q => quote = None,
            (Some(_), _) => {}
            (None, b'\'' | b'"') => quote = Some(b),
            (None, b'{' | b'(' | b'[') => {
                depth += 1;
                if depth > MAX_NPY_HEADER_DEPTH {
                    return Err(Error::input(
                        source,
                        format!(
                            "not a valid .npy file: its header nests brackets more than {MAX_NPY_HEADER_DEPTH} deep"
                        ),
                    ));
                }
            }
            (None, b'}' | b')' | b']') => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    Ok(())
}

/// Parse one `.npy` file's bytes into a demonstration (see the module
/// documentation); `source` names it in errors.
pub fn parse_npy(bytes: &[u8], source: &str) -> Result<Trajectory> {
    check_header(bytes, source)?;
    let npy = NpyFile::new(bytes)
        .map_err(|e| Error::input(source, format!("not a valid .npy file: {e}")))?;
    if npy.uses_pickled_array() {
        return Err(Error::input(
            source,
            "the array holds Python objects (dtype object): expected float64 or float32",
        ));
    }
    let dtype = npy.dtype();
    let size = match &dtype {
        DType::Plain(ts) if ts.type_char() == TypeChar::Float => ts.size_field(),
        _ => 0,
    };
    if size != 8 && size != 4 {
        return Err(Error::input(
            source,
            format!(
                "dtype {} is not supported: expected float64 or float32 (convert with .astype(float))",
                dtype.descr()
            ),
        ));
    }
    let shape: Vec<usize> = npy
        .shape()
        .iter()
        .map(|&n| usize::try_from(n).unwrap_or(usize::MAX))
        .collect();
    let (t, d) = check_demo_shape(&shape).map_err(|m| Error::input(source, m))?;
    // The header's shape must be backed by the bytes that follow it; this
    // keeps a corrupt header from asking for a huge allocation.
    let n = t.checked_mul(d);
    if n.and_then(|n| n.checked_mul(size as usize))
        .is_none_or(|b| b > bytes.len())
    {
        return Err(Error::input(
            source,
            format!(
                "truncated .npy file: shape {} needs more data than the file holds",
                shape_text(&shape)
            ),
        ));
    }
    let order = npy.order();
    let read_err = |e: std::io::Error| Error::input(source, format!("truncated .npy data: {e}"));
    let mut data: Vec<f64> = if size == 8 {
        npy.into_vec::<f64>().map_err(read_err)?
    } else {
        npy.into_vec::<f32>()
            .map_err(read_err)?
            .into_iter()
            .map(f64::from)
            .collect()
    };
    if order == Order::Fortran {
        // Column-major: element (r, c) is at c * t + r.
        let mut c_order = Vec::with_capacity(data.len());
        for r in 0..t {
            for c in 0..d {
                c_order.push(data[c * t + r]);
            }
        }
        data = c_order;
    }
    demo_from_array(source, &shape, data)
}

/// The arrays of an `.npz` archive read from `reader`, in stored order.
fn npz_from_reader<R: Read + Seek>(reader: R, source: &str) -> Result<Vec<Trajectory>> {
    let bad = |e: zip::result::ZipError| {
        Error::input(source, format!("not a valid .npz (zip) archive: {e}"))
    };
    let mut zip = zip::ZipArchive::new(reader).map_err(bad)?;
    let mut out = Vec::new();
    for i in 0..zip.len() {
        let mut member = zip.by_index(i).map_err(bad)?;
        if member.is_dir() {
            continue;
        }
        let name = member.name().map_err(bad)?.into_owned();
        let Some(key) = npyz::npz::array_name_from_file_name(&name) else {
            continue;
        };
        let key = key.to_string();
        let mut bytes = Vec::new();
        member
            .read_to_end(&mut bytes)
            .map_err(|e| Error::input(source, format!("member `{name}`: {e}")))?;
        out.push(parse_npy(&bytes, &format!("{source}[{key}]"))?);
    }
    if out.is_empty() {
        return Err(Error::input(
            source,
            "the archive holds no arrays (no `.npy` members)",
        ));
    }
    Ok(out)
}

/// Parse an `.npz` archive's bytes: one demonstration per array, in stored
/// order, each with source `source[key]`.
pub fn parse_npz(bytes: &[u8], source: &str) -> Result<Vec<Trajectory>> {
    npz_from_reader(Cursor::new(bytes), source)
}

/// Read one `.npy` file.
pub fn read_npy(path: &Path) -> Result<Trajectory> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse_npy(&bytes, &path.display().to_string())
}

/// Read an `.npz` file (see [`parse_npz`]).
pub fn read_npz(path: &Path) -> Result<Vec<Trajectory>> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    npz_from_reader(std::io::BufReader::new(file), &path.display().to_string())
}

fn write_npy_to<W: Write>(w: W, d: &dyn Demonstration) -> std::io::Result<()> {
    let mut writer = npyz::WriteOptions::new()
        .default_dtype()
        .shape(&[d.len() as u64, d.dim() as u64])
        .writer(w)
        .begin_nd()?;
    for t in 0..d.len() {
        writer.extend(d.state(t).iter().copied())?;
    }
    writer.finish()
}

/// A demonstration's states as `.npy` bytes: a little-endian `float64`
/// array of shape `(T, d)` in C order (column names and actions are not
/// kept).
pub fn npy_bytes(d: &dyn Demonstration) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    write_npy_to(&mut out, d).map_err(|e| Error::Invalid(format!("writing .npy: {e}")))?;
    Ok(out)
}

/// An `.npz` archive (uncompressed, as `np.savez` writes) holding one
/// `float64` array per `(key, demonstration)`, in the given order. Keys must
/// be non-empty, distinct and free of NUL characters.
pub fn npz_bytes(arrays: &[(&str, &dyn Demonstration)]) -> Result<Vec<u8>> {
    let fail = |e: &dyn std::fmt::Display| Error::Invalid(format!("writing .npz: {e}"));
    for (i, (key, _)) in arrays.iter().enumerate() {
        if key.is_empty() || key.contains('\0') {
            return Err(Error::Invalid(format!(
                "npz key `{key}` is empty or holds a NUL character"
            )));
        }
        if arrays[..i].iter().any(|(k, _)| k == key) {
            return Err(Error::Invalid(format!("npz key `{key}` appears twice")));
        }
    }
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Stored)
        .last_modified_time(zip::DateTime::default());
    let mut zip = zip::ZipWriter::new(Cursor::new(Vec::new()));
    for (key, d) in arrays {
        zip.start_file(npyz::npz::file_name_from_array_name(key), options)
            .map_err(|e| fail(&e))?;
        write_npy_to(&mut zip, *d).map_err(|e| fail(&e))?;
    }
    Ok(zip.finish().map_err(|e| fail(&e))?.into_inner())
}

/// Write one demonstration as `.npy` (see [`npy_bytes`]), atomically.
pub fn write_npy(path: &Path, d: &dyn Demonstration) -> Result<()> {
    atomic_write(path, &npy_bytes(d)?)
}

/// Write demonstrations as one `.npz` (see [`npz_bytes`]), atomically.
pub fn write_npz(path: &Path, arrays: &[(&str, &dyn Demonstration)]) -> Result<()> {
    atomic_write(path, &npz_bytes(arrays)?)
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_deeply_nested_or_overlong_header_is_refused_before_parsing() {
        // Found by the `demo_binary` fuzz target (a timeout): 107 nested
        // `{` in the header of a 366-byte file.
        let header = |h: &[u8]| {
            let mut b = b"\x93NUMPY\x01\x00".to_vec();
            b.extend_from_slice(&(h.len() as u16).to_le_bytes());
            b.extend_from_slice(h);
            b
        };
        let deep = header(&[b'{'; 107]);
        let e = parse_npy(&deep, "deep.npy").unwrap_err().to_string();
        assert!(
            e.contains("deep.npy") && e.contains("nests brackets"),
            "{e}"
        );
        // Brackets inside quotes do not count; a real header passes the check.
        let quoted = header(b"{'descr': '<f8', 'x': '((((((((((((', 'shape': (2, 1), }");
        assert!(check_header(&quoted, "q.npy").is_ok());
        let long = header(&vec![b' '; MAX_NPY_HEADER_BYTES + 1]);
        let e = parse_npy(&long, "long.npy").unwrap_err().to_string();
        assert!(e.contains("more than the 10000 accepted"), "{e}");
    }

    #[test]
    fn a_header_longer_than_the_file_is_refused_before_allocating() {
        // Found by the `demo_binary` fuzz target: a format-2 header claiming
        // about 3.2 GB, in a 145-byte file.
        let mut bytes = b"\x93NUMPY\x02\x00".to_vec();
        bytes.extend_from_slice(&0xbf7b_0076u32.to_le_bytes());
        bytes.extend_from_slice(&[0xff; 133]);
        let e = parse_npy(&bytes, "big.npy").unwrap_err().to_string();
        assert!(e.contains("big.npy") && e.contains("header claims"), "{e}");
        let mut v1 = b"\x93NUMPY\x01\x00".to_vec();
        v1.extend_from_slice(&0xffffu16.to_le_bytes());
        v1.extend_from_slice(b"{'descr'");
        assert!(
            parse_npy(&v1, "v1.npy")
                .unwrap_err()
                .to_string()
                .contains("header claims")
        );
    }

    use super::*;

    fn demo(d: usize, data: Vec<f64>) -> Trajectory {
        Trajectory::from_rows(d, data, None).unwrap()
    }

    /// Hand-build an `.npy` with the given header dict and raw data.
    fn npy(dict: &str, data: &[u8]) -> Vec<u8> {
        let mut header = dict.to_string();
        while !(10 + header.len() + 1).is_multiple_of(64) {
            header.push(' ');
        }
        header.push('\n');
        let mut out = b"\x93NUMPY\x01\x00".to_vec();
        out.extend((header.len() as u16).to_le_bytes());
        out.extend(header.as_bytes());
        out.extend(data);
        out
    }

    fn f64s(v: &[f64]) -> Vec<u8> {
        v.iter().flat_map(|x| x.to_le_bytes()).collect()
    }

    fn err_npy(bytes: &[u8]) -> String {
        parse_npy(bytes, "d.npy").unwrap_err().to_string()
    }

    #[test]
    fn npy_round_trip_and_layout() {
        let t = demo(2, vec![1.0, 2.0, 3.0, 4.5, -5.0, 6.0]);
        let bytes = npy_bytes(&t).unwrap();
        let back = parse_npy(&bytes, "d.npy").unwrap();
        assert_eq!(back.data(), t.data());
        assert_eq!(back.column_names(), ["x0", "x1"]);
        assert_eq!(back.source(), "d.npy");
        assert!(back.actions().is_none());
        // The same array as numpy writes it (little-endian float64, C order).
        let hand = npy(
            "{'descr': '<f8', 'fortran_order': False, 'shape': (3, 2), }",
            &f64s(t.data()),
        );
        assert_eq!(parse_npy(&hand, "h.npy").unwrap().data(), t.data());
    }

    #[test]
    fn npy_float32_big_endian_and_fortran_order() {
        let f32le: Vec<u8> = [1.0f32, 2.5, -3.0, 4.0]
            .iter()
            .flat_map(|x| x.to_le_bytes())
            .collect();
        let t = parse_npy(
            &npy(
                "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 2), }",
                &f32le,
            ),
            "d.npy",
        )
        .unwrap();
        assert_eq!(t.data(), [1.0, 2.5, -3.0, 4.0]);
        let be: Vec<u8> = [1.0f64, 2.0].iter().flat_map(|x| x.to_be_bytes()).collect();
        let t = parse_npy(
            &npy(
                "{'descr': '>f8', 'fortran_order': False, 'shape': (1, 2), }",
                &be,
            ),
            "d.npy",
        )
        .unwrap();
        assert_eq!(t.data(), [1.0, 2.0]);
        // Fortran order: the columns are stored one after the other.
        let t = parse_npy(
            &npy(
                "{'descr': '<f8', 'fortran_order': True, 'shape': (3, 2), }",
                &f64s(&[1.0, 2.0, 3.0, 10.0, 20.0, 30.0]),
            ),
            "d.npy",
        )
        .unwrap();
        assert_eq!(t.data(), [1.0, 10.0, 2.0, 20.0, 3.0, 30.0]);
    }

    #[test]
    fn npy_bad_input_is_one_line() {
        let e = err_npy(&npy(
            "{'descr': '<f8', 'fortran_order': False, 'shape': (3,), }",
            &f64s(&[1.0, 2.0, 3.0]),
        ));
        assert_eq!(
            e,
            "d.npy: expected a 2-D array (steps × columns), found a 1-D array of shape (3,)"
        );
        let e = err_npy(&npy(
            "{'descr': '<f8', 'fortran_order': False, 'shape': (1, 1, 2), }",
            &f64s(&[1.0, 2.0]),
        ));
        assert!(e.contains("found a 3-D array of shape (1, 1, 2)"), "{e}");
        let e = err_npy(&npy(
            "{'descr': '<f8', 'fortran_order': False, 'shape': (0, 2), }",
            &[],
        ));
        assert_eq!(
            e,
            "d.npy: empty demonstration: the array has no rows (shape (0, 2))"
        );
        let e = err_npy(&npy(
            "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 2), }",
            &f64s(&[1.0, 2.0, f64::NAN, 4.0]),
        ));
        assert_eq!(e, "d.npy: row 1, column 0 (`x0`): value NaN is not finite");
        let e = err_npy(&npy(
            "{'descr': '<f8', 'fortran_order': False, 'shape': (1, 2), }",
            &f64s(&[1.0, f64::NEG_INFINITY]),
        ));
        assert_eq!(e, "d.npy: row 0, column 1 (`x1`): value -inf is not finite");
        let e = err_npy(&npy(
            "{'descr': '<i8', 'fortran_order': False, 'shape': (1, 2), }",
            &[0; 16],
        ));
        assert!(e.starts_with("d.npy: dtype '<i8' is not supported"), "{e}");
        let e = err_npy(&npy(
            "{'descr': '<f8', 'fortran_order': False, 'shape': (4, 2), }",
            &f64s(&[1.0, 2.0]),
        ));
        assert!(e.starts_with("d.npy: truncated .npy"), "{e}");
        let e = err_npy(&npy(
            "{'descr': '<f8', 'fortran_order': False, 'shape': (4000000000, 4000000000), }",
            &f64s(&[1.0, 2.0]),
        ));
        assert!(e.starts_with("d.npy: truncated .npy"), "{e}");
        let e = err_npy(b"not numpy at all");
        assert!(e.starts_with("d.npy: not a valid .npy file"), "{e}");
        assert!(!e.contains('\n'));
        let e = err_npy(&[]);
        assert!(e.starts_with("d.npy: not a valid .npy file"), "{e}");
    }

    #[test]
    fn npz_keeps_stored_order_and_names_each_array() {
        let a = demo(2, vec![1.0, 2.0, 3.0, 4.0]);
        let b = demo(2, vec![5.0, 6.0]);
        let c = demo(2, vec![7.0, 8.0, 9.0, 10.0, 11.0, 12.0]);
        let bytes = npz_bytes(&[("zeta", &a), ("arr_10", &b), ("arr_2", &c)]).unwrap();
        let back = parse_npz(&bytes, "d.npz").unwrap();
        let sources: Vec<&str> = back.iter().map(|t| t.source()).collect();
        assert_eq!(sources, ["d.npz[zeta]", "d.npz[arr_10]", "d.npz[arr_2]"]);
        assert_eq!(back[0].data(), a.data());
        assert_eq!(back[1].data(), b.data());
        assert_eq!(back[2].data(), c.data());
        // Deterministic bytes: the same arrays give the same archive.
        assert_eq!(
            npz_bytes(&[("zeta", &a), ("arr_10", &b), ("arr_2", &c)]).unwrap(),
            bytes
        );
        assert!(npz_bytes(&[("k", &a), ("k", &b)]).is_err());
        assert!(npz_bytes(&[("", &a)]).is_err());
    }

    #[test]
    fn npz_bad_input_is_one_line() {
        let e = parse_npz(b"PK\x03\x04 broken", "d.npz")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("d.npz: not a valid .npz (zip) archive"),
            "{e}"
        );
        // A bad member is named by its key.
        let mut zip = zip::ZipWriter::new(Cursor::new(Vec::new()));
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Stored);
        zip.start_file("good.npy", opts).unwrap();
        zip.write_all(&npy_bytes(&demo(1, vec![1.0])).unwrap())
            .unwrap();
        zip.start_file("notes.txt", opts).unwrap();
        zip.write_all(b"ignored").unwrap();
        zip.start_file("flat.npy", opts).unwrap();
        zip.write_all(&npy(
            "{'descr': '<f8', 'fortran_order': False, 'shape': (2,), }",
            &f64s(&[1.0, 2.0]),
        ))
        .unwrap();
        let bytes = zip.finish().unwrap().into_inner();
        let e = parse_npz(&bytes, "d.npz").unwrap_err().to_string();
        assert_eq!(
            e,
            "d.npz[flat]: expected a 2-D array (steps × columns), found a 1-D array of shape (2,)"
        );
        // An archive with no arrays.
        let mut zip = zip::ZipWriter::new(Cursor::new(Vec::new()));
        zip.start_file("notes.txt", opts).unwrap();
        zip.write_all(b"x").unwrap();
        let bytes = zip.finish().unwrap().into_inner();
        let e = parse_npz(&bytes, "d.npz").unwrap_err().to_string();
        assert_eq!(e, "d.npz: the archive holds no arrays (no `.npy` members)");
    }

    #[test]
    fn npz_reads_deflated_members() {
        let a = demo(3, vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let mut zip = zip::ZipWriter::new(Cursor::new(Vec::new()));
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated);
        zip.start_file("a.npy", opts).unwrap();
        zip.write_all(&npy_bytes(&a).unwrap()).unwrap();
        let bytes = zip.finish().unwrap().into_inner();
        assert_eq!(parse_npz(&bytes, "d.npz").unwrap()[0].data(), a.data());
    }

    #[test]
    fn arrays_are_checked() {
        let e = demo_from_array("a", &[2, 2], vec![1.0; 3])
            .unwrap_err()
            .to_string();
        assert_eq!(e, "a: 3 values do not fill an array of shape (2, 2)");
        let e = demo_from_array("a", &[2, 0], vec![])
            .unwrap_err()
            .to_string();
        assert_eq!(e, "a: the array has no columns (shape (2, 0))");
        let e = demo_from_array("a", &[], vec![1.0])
            .unwrap_err()
            .to_string();
        assert!(e.contains("found a 0-D array"), "{e}");
    }
}
