//! Parquet demonstrations in the LeRobot layout (feature `parquet`).
//!
//! One row per frame. Required columns: `episode_index` and `frame_index`
//! (integers) and the state column (default `observation.state`): a list,
//! large list or fixed-size list of `float32`/`float64`, or a plain float
//! column for a one-dimensional state. Optional: `action`, an integer
//! column or a one-element list of integers (floats with integral values are
//! accepted); a list of several values per frame is a continuous action,
//! which this toolkit does not use, and is left out. Every other column is
//! ignored (only the needed columns are decoded).
//!
//! One file gives one demonstration per episode, in increasing
//! `episode_index`, each sorted by `frame_index`; its columns are named
//! `x0 .. x{d-1}` and its source is `file.parquet[episode N]`. Rows in
//! errors are 0-based row numbers of the file.
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use arrow_array::cast::AsArray;
use arrow_array::types::{
    Float32Type, Float64Type, Int8Type, Int16Type, Int32Type, Int64Type, UInt8Type, UInt16Type,
    UInt32Type, UInt64Type,
};
use arrow_array::{Array, ArrayRef, FixedSizeListArray, Float64Array, Int64Array, RecordBatch};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ProjectionMask;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::file::reader::ChunkReader;

use crate::demo::{Demonstration, Trajectory};
use crate::error::{Error, Result};
use crate::io::atomic_write;
use crate::io::numpy::default_columns;

const EPISODE: &str = "episode_index";
const FRAME: &str = "frame_index";
const ACTION: &str = "action";

/// Read a Parquet file's episodes (see the module documentation), the state
/// taken from list column `column`.
pub fn read_parquet(path: &Path, column: &str) -> Result<Vec<Trajectory>> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    read_guarded(file, &path.display().to_string(), column)
}

/// [`read_parquet`] on a file's bytes; `source` names it in errors.
pub fn parse_parquet(bytes: Vec<u8>, source: &str, column: &str) -> Result<Vec<Trajectory>> {
    read_guarded(bytes::Bytes::from(bytes), source, column)
}

/// Run the reader, turning a panic inside the `parquet` crate (possible on
/// a corrupt file) into an input error.
fn read_guarded<R: ChunkReader + 'static>(
    reader: R,
    source: &str,
    column: &str,
) -> Result<Vec<Trajectory>> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        read_episodes(reader, source, column)
    }))
    .unwrap_or_else(|p| {
        let why = p
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| p.downcast_ref::<&str>().copied())
            .unwrap_or("unknown failure");
        Err(Error::input(
            source,
            format!("corrupt Parquet file (the reader failed: {why})"),
        ))
    })
}

/// The message of a failure to decode the rows from `row0` on; a codec
/// left out of this build is named with the way around it.
fn decode_error(e: &str, row0: usize) -> String {
    const DISABLED: &str = "Disabled feature at compile time: ";
    match e.find(DISABLED) {
        Some(i) => format!(
            "compressed with {}, which this build does not decode (it reads snappy, pyarrow's default, and uncompressed files): rewrite it with pyarrow.parquet.write_table(table, path)",
            e[i + DISABLED.len()..].trim()
        ),
        None => format!("decoding the rows from row {row0}: {e}"),
    }
}

/// How a column's values are laid out.
#[derive(Clone, Copy, PartialEq)]
enum Shape {
    /// One value per row.
    Scalar,
    /// A list per row.
    List,
}

fn list_element(t: &DataType) -> Option<&DataType> {
    match t {
        DataType::List(f) | DataType::LargeList(f) | DataType::FixedSizeList(f, _) => {
            Some(f.data_type())
        }
        _ => None,
    }
}

fn is_float(t: &DataType) -> bool {
    matches!(t, DataType::Float32 | DataType::Float64)
}

/// The shape of a column whose values (or list elements) must satisfy `ok`.
fn column_shape(t: &DataType, ok: fn(&DataType) -> bool) -> Option<Shape> {
    match list_element(t) {
        Some(e) if ok(e) => Some(Shape::List),
        Some(_) => None,
        None if ok(t) => Some(Shape::Scalar),
        None => None,
    }
}

/// A column's rows as `(first child index, length)`, `None` for a null row;
/// with the flat child values.
fn list_rows(a: &dyn Array) -> (Vec<Option<(usize, usize)>>, ArrayRef) {
    let n = a.len();
    let valid = |i: usize| a.is_valid(i);
    if let Some(l) = a.as_list_opt::<i32>() {
        let o = l.value_offsets();
        let rows = (0..n)
            .map(|i| valid(i).then(|| (o[i] as usize, (o[i + 1] - o[i]) as usize)))
            .collect();
        (rows, l.values().clone())
    } else if let Some(l) = a.as_list_opt::<i64>() {
        let o = l.value_offsets();
        let rows = (0..n)
            .map(|i| valid(i).then(|| (o[i] as usize, (o[i + 1] - o[i]) as usize)))
            .collect();
        (rows, l.values().clone())
    } else if let Some(l) = a.as_fixed_size_list_opt() {
        let len = l.value_length() as usize;
        let rows = (0..n)
            .map(|i| valid(i).then(|| (l.value_offset_at(i), len)))
            .collect();
        (rows, l.values().clone())
    } else {
        // A scalar column: row i is element i.
        let rows = (0..n).map(|i| valid(i).then_some((i, 1))).collect();
        (
            rows,
            Arc::new(arrow_array::new_null_array(&DataType::Null, 0)) as ArrayRef,
        )
    }
}

/// A float array's values as `f64`, `None` for nulls.
fn floats(a: &dyn Array) -> Option<Vec<Option<f64>>> {
    if let Some(v) = a.as_primitive_opt::<Float64Type>() {
        Some(v.iter().collect())
    } else {
        a.as_primitive_opt::<Float32Type>()
            .map(|v| v.iter().map(|x| x.map(f64::from)).collect())
    }
}

/// An integer array's values as `i128` (every integer type fits), `None`
/// for nulls.
fn integers(a: &dyn Array) -> Option<Vec<Option<i128>>> {
    macro_rules! try_type {
        ($($t:ty),*) => {
            $(if let Some(v) = a.as_primitive_opt::<$t>() {
                return Some(v.iter().map(|x| x.map(i128::from)).collect());
            })*
        };
    }
    try_type!(
        Int64Type, Int32Type, Int16Type, Int8Type, UInt64Type, UInt32Type, UInt16Type, UInt8Type
    );
    None
}

/// The file's columns, for a "missing column" message.
fn column_list(schema: &Schema) -> String {
    let names: Vec<&str> = schema.fields().iter().map(|f| f.name().as_str()).collect();
    if names.len() > 12 {
        format!("{}, ... ({} columns)", names[..12].join(", "), names.len())
    } else {
        names.join(", ")
    }
}

/// One frame: its episode, its frame index, its file row.
struct Frame {
    episode: i128,
    frame: i128,
    row: usize,
}

fn read_episodes<R: ChunkReader + 'static>(
    reader: R,
    source: &str,
    column: &str,
) -> Result<Vec<Trajectory>> {
    let err = |m: String| Error::input(source, m);
    let builder = ParquetRecordBatchReaderBuilder::try_new(reader)
        .map_err(|e| err(format!("not a readable Parquet file: {e}")))?;
    let schema = builder.schema().clone();
    let find = |name: &str| schema.fields().iter().position(|f| f.name() == name);
    let need = |name: &str| {
        find(name).ok_or_else(|| {
            err(format!(
                "missing column `{name}` (the file has: {})",
                column_list(&schema)
            ))
        })
    };
    let (ep_i, fr_i, st_i) = (need(EPISODE)?, need(FRAME)?, need(column)?);
    for i in [ep_i, fr_i] {
        let f = &schema.fields()[i];
        if integers(&arrow_array::new_empty_array(f.data_type())).is_none() {
            return Err(err(format!(
                "column `{}`: type {} is not an integer type",
                f.name(),
                f.data_type()
            )));
        }
    }
    let st_type = schema.fields()[st_i].data_type().clone();
    let st_shape = column_shape(&st_type, is_float).ok_or_else(|| {
        err(format!(
            "column `{column}`: type {st_type} is not a list of floats (float32 or float64)"
        ))
    })?;
    let is_number =
        |t: &DataType| is_float(t) || integers(&arrow_array::new_empty_array(t)).is_some();
    let action = match find(ACTION).filter(|_| column != ACTION) {
        None => None,
        Some(i) => {
            let t = schema.fields()[i].data_type().clone();
            match (column_shape(&t, is_number), &t) {
                (None, _) => {
                    return Err(err(format!(
                        "column `action`: type {t} is neither an integer nor a list of one integer"
                    )));
                }
                // A fixed list of several values: continuous actions, left out.
                (_, DataType::FixedSizeList(_, n)) if *n != 1 => None,
                (Some(shape), _) => Some((i, shape)),
            }
        }
    };
    let mut roots = vec![ep_i, fr_i, st_i];
    roots.extend(action.map(|(i, _)| i));
    let mask = ProjectionMask::roots(builder.parquet_schema(), roots);
    let batches = builder
        .with_projection(mask)
        .build()
        .map_err(|e| err(format!("not a readable Parquet file: {e}")))?;

    let mut frames: Vec<Frame> = Vec::new();
    let mut states: Vec<f64> = Vec::new();
    let mut dim: Option<usize> = None;
    let mut actions: Vec<Option<i128>> = Vec::new();
    let mut action = action;
    let mut row0 = 0usize;
    for batch in batches {
        let batch: RecordBatch = batch.map_err(|e| err(decode_error(&e.to_string(), row0)))?;
        let col = |name: &str| batch.column_by_name(name).expect("projected column");
        let eps = integers(col(EPISODE).as_ref()).expect("checked type");
        let frs = integers(col(FRAME).as_ref()).expect("checked type");
        let (rows, values) = list_rows(col(column).as_ref());
        let values = match st_shape {
            Shape::List => floats(values.as_ref()),
            Shape::Scalar => floats(col(column).as_ref()),
        }
        .expect("checked type");
        for r in 0..batch.num_rows() {
            let row = row0 + r;
            let (Some(episode), Some(frame)) = (eps[r], frs[r]) else {
                let name = if eps[r].is_none() { EPISODE } else { FRAME };
                return Err(err(format!("column `{name}`, row {row}: null")));
            };
            let at = |what: String| {
                err(format!(
                    "column `{column}`, row {row} (episode {episode}, frame {frame}): {what}"
                ))
            };
            let (start, len) = rows[r].ok_or_else(|| at("null".into()))?;
            if len == 0 {
                return Err(at("the state list is empty".into()));
            }
            match dim {
                None => dim = Some(len),
                Some(d) if d != len => {
                    return Err(at(format!(
                        "ragged list: {len} values, where row 0 has {d}"
                    )));
                }
                Some(_) => {}
            }
            for k in 0..len {
                let v = values[start + k].ok_or_else(|| at(format!("element {k} is null")))?;
                if !v.is_finite() {
                    return Err(at(format!("element {k} (`x{k}`): value {v} is not finite")));
                }
                states.push(v);
            }
            frames.push(Frame {
                episode,
                frame,
                row,
            });
        }
        if let Some((_, shape)) = action {
            match read_actions(&batch, shape, row0, source)? {
                Some(a) => actions.extend(a),
                // A list of several values: continuous actions, left out.
                None => {
                    action = None;
                    actions.clear();
                }
            }
        }
        row0 += batch.num_rows();
    }
    let Some(d) = dim else {
        return Err(err("empty demonstration: the file has no rows".to_string()));
    };

    let mut episodes: BTreeMap<i128, Vec<usize>> = BTreeMap::new();
    for (i, f) in frames.iter().enumerate() {
        episodes.entry(f.episode).or_default().push(i);
    }
    let mut out = Vec::with_capacity(episodes.len());
    for (episode, mut idx) in episodes {
        idx.sort_by_key(|&i| frames[i].frame);
        if let Some(w) = idx
            .windows(2)
            .find(|w| frames[w[0]].frame == frames[w[1]].frame)
        {
            return Err(err(format!(
                "column `{FRAME}`: episode {episode} has frame {} twice (rows {} and {})",
                frames[w[0]].frame, frames[w[0]].row, frames[w[1]].row
            )));
        }
        let mut data = Vec::with_capacity(idx.len() * d);
        for &i in &idx {
            data.extend_from_slice(&states[i * d..(i + 1) * d]);
        }
        let acts =
            match action {
                None => None,
                Some(_) => Some(
                    idx.iter()
                        .map(|&i| {
                            let f = &frames[i];
                            actions[i].and_then(|a| usize::try_from(a).ok()).ok_or_else(|| {
                            err(format!(
                                "column `action`, row {} (episode {episode}, frame {}): null",
                                f.row, f.frame
                            ))
                        })
                        })
                        .collect::<Result<Vec<usize>>>()?,
                ),
            };
        let name = format!("{source}[episode {episode}]");
        let t = Trajectory::new(default_columns(d), data, acts)
            .map_err(|e| Error::input(&name, e.to_string()))?;
        out.push(t.with_source(name));
    }
    Ok(out)
}

/// The actions of one batch (`None` when the column holds several values
/// per row, i.e. continuous actions). Integral floats are accepted;
/// anything else that is not a non-negative integer is an error naming the
/// row.
fn read_actions(
    batch: &RecordBatch,
    shape: Shape,
    row0: usize,
    source: &str,
) -> Result<Option<Vec<Option<i128>>>> {
    let col = batch.column_by_name(ACTION).expect("projected column");
    let (rows, values) = match shape {
        Shape::List => list_rows(col.as_ref()),
        Shape::Scalar => ((0..col.len()).map(|i| Some((i, 1))).collect(), col.clone()),
    };
    if shape == Shape::List
        && row0 == 0
        && rows
            .iter()
            .flatten()
            .next()
            .is_some_and(|&(_, len)| len > 1)
    {
        return Ok(None);
    }
    let bad = |r: usize, what: String| {
        Error::input(source, format!("column `action`, row {}: {what}", row0 + r))
    };
    let as_int: Vec<Option<i128>> = match integers(values.as_ref()) {
        Some(v) => v,
        None => floats(values.as_ref())
            .expect("checked type")
            .into_iter()
            .map(|x| {
                x.map(|x| {
                    if x.fract() == 0.0 && x.abs() < 1e15 {
                        x as i128
                    } else {
                        i128::MIN
                    }
                })
            })
            .collect(),
    };
    let float_values = floats(values.as_ref());
    let mut out = Vec::with_capacity(rows.len());
    for (r, cell) in rows.iter().enumerate() {
        let Some((start, len)) = *cell else {
            return Err(bad(r, "null".into()));
        };
        if len != 1 {
            return Err(bad(
                r,
                format!("{len} values, where an action is one integer"),
            ));
        }
        let Some(a) = as_int[start] else {
            return Err(bad(r, "null".into()));
        };
        if a == i128::MIN {
            let v = float_values
                .as_ref()
                .and_then(|f| f[start])
                .unwrap_or(f64::NAN);
            return Err(bad(r, format!("action {v} is not an integer")));
        }
        if a < 0 || usize::try_from(a).is_err() {
            return Err(bad(r, format!("action {a} is not a non-negative integer")));
        }
        out.push(Some(a));
    }
    Ok(Some(out))
}

/// Demonstrations as a Parquet file in the LeRobot layout (snappy
/// compressed): `index`, `episode_index` (the demonstration's position),
/// `frame_index`, the state as a fixed-size list of `float64` in column
/// `column`, and `action` (int64) when every demonstration has actions.
pub fn parquet_bytes(demos: &[&dyn Demonstration], column: &str) -> Result<Vec<u8>> {
    let fail = |e: &dyn std::fmt::Display| Error::Invalid(format!("writing Parquet: {e}"));
    let Some(first) = demos.first() else {
        return Err(Error::Invalid(
            "writing Parquet: no demonstration given".into(),
        ));
    };
    let d = first.dim();
    if let Some(bad) = demos.iter().find(|x| x.dim() != d) {
        return Err(Error::Invalid(format!(
            "writing Parquet: {} has {} columns, {} has {d}",
            bad.source(),
            bad.dim(),
            first.source()
        )));
    }
    if [EPISODE, FRAME, ACTION, "index"].contains(&column) {
        return Err(Error::Invalid(format!(
            "writing Parquet: the state column cannot be named `{column}`"
        )));
    }
    let with_actions = demos
        .iter()
        .all(|x| (0..x.len()).all(|t| x.action(t).is_some()));
    let (mut index, mut episode, mut frame, mut values, mut acts) =
        (vec![], vec![], vec![], vec![], vec![]);
    for (e, x) in demos.iter().enumerate() {
        for t in 0..x.len() {
            index.push(index.len() as i64);
            episode.push(e as i64);
            frame.push(t as i64);
            values.extend_from_slice(x.state(t));
            if with_actions {
                acts.push(x.action(t).unwrap_or(0) as i64);
            }
        }
    }
    let item = Arc::new(Field::new("item", DataType::Float64, false));
    let mut fields = vec![
        Field::new("index", DataType::Int64, false),
        Field::new(EPISODE, DataType::Int64, false),
        Field::new(FRAME, DataType::Int64, false),
        Field::new(
            column,
            DataType::FixedSizeList(item.clone(), d as i32),
            false,
        ),
    ];
    let state =
        FixedSizeListArray::try_new(item, d as i32, Arc::new(Float64Array::from(values)), None)
            .map_err(|e| fail(&e))?;
    let mut cols: Vec<ArrayRef> = vec![
        Arc::new(Int64Array::from(index)),
        Arc::new(Int64Array::from(episode)),
        Arc::new(Int64Array::from(frame)),
        Arc::new(state),
    ];
    if with_actions {
        fields.push(Field::new(ACTION, DataType::Int64, false));
        cols.push(Arc::new(Int64Array::from(acts)));
    }
    let schema = Arc::new(Schema::new(fields));
    let batch = RecordBatch::try_new(schema.clone(), cols).map_err(|e| fail(&e))?;
    let props = parquet::file::properties::WriterProperties::builder()
        .set_compression(parquet::basic::Compression::SNAPPY)
        .build();
    let mut out = Vec::new();
    let mut w = parquet::arrow::ArrowWriter::try_new(&mut out, schema, Some(props))
        .map_err(|e| fail(&e))?;
    w.write(&batch).map_err(|e| fail(&e))?;
    w.close().map_err(|e| fail(&e))?;
    Ok(out)
}

/// Write demonstrations as one Parquet file (see [`parquet_bytes`]), atomically.
pub fn write_parquet(path: &Path, demos: &[&dyn Demonstration], column: &str) -> Result<()> {
    atomic_write(path, &parquet_bytes(demos, column)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use arrow_array::builder::{Float32Builder, Float64Builder, Int64Builder, ListBuilder};
    use arrow_array::{Float32Array, StringArray};

    const S: &str = "observation.state";

    /// A Parquet file with the given columns.
    fn file(cols: Vec<(&str, ArrayRef)>) -> Vec<u8> {
        let fields: Vec<Field> = cols
            .iter()
            .map(|(n, a)| Field::new(*n, a.data_type().clone(), true))
            .collect();
        let schema = Arc::new(Schema::new(fields));
        let batch =
            RecordBatch::try_new(schema.clone(), cols.into_iter().map(|(_, a)| a).collect())
                .unwrap();
        let mut out = Vec::new();
        let mut w = parquet::arrow::ArrowWriter::try_new(&mut out, schema, None).unwrap();
        w.write(&batch).unwrap();
        w.close().unwrap();
        out
    }

    fn ints(v: &[i64]) -> ArrayRef {
        Arc::new(Int64Array::from(v.to_vec()))
    }

    /// A `list<float64>` column; `None` rows are null, NaN stays NaN.
    fn list64(rows: &[Option<&[f64]>]) -> ArrayRef {
        let mut b = ListBuilder::new(Float64Builder::new());
        for r in rows {
            match r {
                Some(v) => {
                    b.values().append_slice(v);
                    b.append(true);
                }
                None => b.append(false),
            }
        }
        Arc::new(b.finish())
    }

    fn read(bytes: Vec<u8>) -> Result<Vec<Trajectory>> {
        parse_parquet(bytes, "d.parquet", S)
    }

    fn err(bytes: Vec<u8>) -> String {
        let e = read(bytes).unwrap_err().to_string();
        assert!(!e.contains('\n'), "{e}");
        e
    }

    /// Two episodes with three frames, in a scrambled row order.
    fn lerobot(state: ArrayRef) -> Vec<(&'static str, ArrayRef)> {
        vec![
            ("episode_index", ints(&[1, 0, 0, 1, 0])),
            ("frame_index", ints(&[1, 2, 0, 0, 1])),
            (S, state),
            ("timestamp", Arc::new(Float32Array::from(vec![0.0; 5]))),
        ]
    }

    #[test]
    fn round_trip_with_actions() {
        let a = Trajectory::from_rows(2, vec![1.0, 2.0, 3.0, 4.0], Some(vec![0, 3])).unwrap();
        let b = Trajectory::from_rows(2, vec![-1.5, 0.25], Some(vec![1])).unwrap();
        let bytes = parquet_bytes(&[&a, &b], "obs").unwrap();
        let back = parse_parquet(bytes.clone(), "d.parquet", "obs").unwrap();
        assert_eq!(back.len(), 2);
        assert_eq!(back[0].data(), a.data());
        assert_eq!(back[0].actions(), a.actions());
        assert_eq!(back[1].data(), b.data());
        assert_eq!(back[1].actions(), b.actions());
        assert_eq!(back[0].column_names(), ["x0", "x1"]);
        assert_eq!(back[1].source(), "d.parquet[episode 1]");
        let e = parse_parquet(bytes, "d.parquet", S)
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "d.parquet: missing column `observation.state` (the file has: index, episode_index, frame_index, obs, action)"
        );
    }

    #[test]
    fn episodes_and_frames_are_sorted_and_list_types_accepted() {
        let rows: [&[f64]; 5] = [
            &[11.0, 1.1],
            &[2.0, 0.2],
            &[0.0, 0.0],
            &[10.0, 1.0],
            &[1.0, 0.1],
        ];
        let want0 = [0.0, 0.0, 1.0, 0.1, 2.0, 0.2];
        let want1 = [10.0, 1.0, 11.0, 1.1];
        let check = |state: ArrayRef| {
            let t = read(file(lerobot(state))).unwrap();
            assert_eq!(t.len(), 2);
            assert_eq!(t[0].data(), want0);
            assert_eq!(t[1].data(), want1);
            assert_eq!(t[0].source(), "d.parquet[episode 0]");
            assert!(t[0].actions().is_none());
        };
        check(list64(&rows.map(Some)));
        // float32 in a fixed-size list (values exactly representable).
        let mut b = arrow_array::builder::FixedSizeListBuilder::new(Float32Builder::new(), 2);
        for r in rows {
            for v in r {
                b.values().append_value(*v as f32);
            }
            b.append(true);
        }
        let t = read(file(lerobot(Arc::new(b.finish())))).unwrap();
        assert_eq!(t[1].data().len(), 4);
        assert!((t[1].data()[3] - 1.1).abs() < 1e-6);
        // A plain float column: a one-dimensional state.
        let t = read(file(lerobot(Arc::new(Float64Array::from(vec![
            11.0, 2.0, 0.0, 10.0, 1.0,
        ])))))
        .unwrap();
        assert_eq!(t[0].data(), [0.0, 1.0, 2.0]);
        assert_eq!(t[0].column_names(), ["x0"]);
    }

    #[test]
    fn actions_integer_or_one_element_list_or_left_out_when_continuous() {
        let state = || list64(&[Some(&[0.0]), Some(&[1.0])]);
        let base = || {
            vec![
                ("episode_index", ints(&[0, 0])),
                ("frame_index", ints(&[0, 1])),
                (S, state()),
            ]
        };
        let mut c = base();
        c.push(("action", ints(&[2, 0])));
        assert_eq!(read(file(c)).unwrap()[0].actions(), Some(&[2, 0][..]));
        let mut c = base();
        let mut b = ListBuilder::new(Int64Builder::new());
        for a in [1, 4] {
            b.values().append_value(a);
            b.append(true);
        }
        c.push(("action", Arc::new(b.finish())));
        assert_eq!(read(file(c)).unwrap()[0].actions(), Some(&[1, 4][..]));
        let mut c = base();
        c.push(("action", list64(&[Some(&[1.0]), Some(&[3.0])])));
        assert_eq!(read(file(c)).unwrap()[0].actions(), Some(&[1, 3][..]));
        // Continuous two-dimensional actions are not discrete actions.
        let mut c = base();
        c.push(("action", list64(&[Some(&[0.1, 0.2]), Some(&[0.3, 0.4])])));
        assert!(read(file(c)).unwrap()[0].actions().is_none());
        // Non-integer, negative, null or ragged actions are errors.
        let mut c = base();
        c.push(("action", Arc::new(Float64Array::from(vec![1.0, 0.5]))));
        assert_eq!(
            err(file(c)),
            "d.parquet: column `action`, row 1: action 0.5 is not an integer"
        );
        let mut c = base();
        c.push(("action", ints(&[-1, 0])));
        assert_eq!(
            err(file(c)),
            "d.parquet: column `action`, row 0: action -1 is not a non-negative integer"
        );
        let mut c = base();
        c.push(("action", Arc::new(Int64Array::from(vec![Some(1), None]))));
        assert_eq!(err(file(c)), "d.parquet: column `action`, row 1: null");
        let mut c = base();
        c.push(("action", list64(&[Some(&[1.0]), Some(&[1.0, 2.0])])));
        assert_eq!(
            err(file(c)),
            "d.parquet: column `action`, row 1: 2 values, where an action is one integer"
        );
        let mut c = base();
        c.push(("action", Arc::new(StringArray::from(vec!["a", "b"]))));
        assert!(err(file(c)).starts_with("d.parquet: column `action`: type Utf8"));
    }

    #[test]
    fn bad_state_columns_are_one_line_errors() {
        let two = |state: ArrayRef| {
            file(vec![
                ("episode_index", ints(&[0, 0, 0])),
                ("frame_index", ints(&[0, 1, 2])),
                (S, state),
            ])
        };
        assert_eq!(
            err(two(list64(&[
                Some(&[1.0, 2.0]),
                Some(&[1.0, 2.0]),
                Some(&[1.0, 2.0, 3.0])
            ]))),
            "d.parquet: column `observation.state`, row 2 (episode 0, frame 2): ragged list: 3 values, where row 0 has 2"
        );
        assert_eq!(
            err(two(list64(&[
                Some(&[1.0, 2.0]),
                Some(&[1.0, f64::NAN]),
                Some(&[1.0, 2.0])
            ]))),
            "d.parquet: column `observation.state`, row 1 (episode 0, frame 1): element 1 (`x1`): value NaN is not finite"
        );
        assert_eq!(
            err(two(list64(&[Some(&[1.0]), None, Some(&[1.0])]))),
            "d.parquet: column `observation.state`, row 1 (episode 0, frame 1): null"
        );
        assert_eq!(
            err(two(list64(&[Some(&[]), Some(&[]), Some(&[])]))),
            "d.parquet: column `observation.state`, row 0 (episode 0, frame 0): the state list is empty"
        );
        assert_eq!(
            err(two(Arc::new(StringArray::from(vec!["a", "b", "c"])))),
            "d.parquet: column `observation.state`: type Utf8 is not a list of floats (float32 or float64)"
        );
        // No rows at all.
        assert_eq!(
            err(file(vec![
                ("episode_index", ints(&[])),
                ("frame_index", ints(&[])),
                (S, list64(&[])),
            ])),
            "d.parquet: empty demonstration: the file has no rows"
        );
        // A frame twice in one episode.
        assert_eq!(
            err(file(vec![
                ("episode_index", ints(&[0, 0])),
                ("frame_index", ints(&[3, 3])),
                (S, list64(&[Some(&[1.0]), Some(&[2.0])])),
            ])),
            "d.parquet: column `frame_index`: episode 0 has frame 3 twice (rows 0 and 1)"
        );
        // Missing index columns, and a float index.
        let e = err(file(vec![
            ("frame_index", ints(&[0])),
            (S, list64(&[Some(&[1.0])])),
        ]));
        assert_eq!(
            e,
            "d.parquet: missing column `episode_index` (the file has: frame_index, observation.state)"
        );
        let e = err(file(vec![
            ("episode_index", Arc::new(Float64Array::from(vec![0.0]))),
            ("frame_index", ints(&[0])),
            (S, list64(&[Some(&[1.0])])),
        ]));
        assert_eq!(
            e,
            "d.parquet: column `episode_index`: type Float64 is not an integer type"
        );
    }

    #[test]
    fn not_parquet_is_one_line() {
        let e = err(b"PAR1 this is not a parquet file PAR1".to_vec());
        assert!(
            e.starts_with("d.parquet: not a readable Parquet file"),
            "{e}"
        );
        let e = err(Vec::new());
        assert!(
            e.starts_with("d.parquet: not a readable Parquet file"),
            "{e}"
        );
        assert_eq!(
            decode_error("Parquet error: Disabled feature at compile time: zstd", 0),
            "compressed with zstd, which this build does not decode (it reads snappy, pyarrow's default, and uncompressed files): rewrite it with pyarrow.parquet.write_table(table, path)"
        );
        assert_eq!(decode_error("EOF", 7), "decoding the rows from row 7: EOF");
        // A valid file cut short.
        let a = Trajectory::from_rows(1, vec![1.0, 2.0], None).unwrap();
        let mut bytes = parquet_bytes(&[&a], S).unwrap();
        bytes.truncate(bytes.len() / 2);
        assert!(err(bytes).starts_with("d.parquet: "));
    }
}
