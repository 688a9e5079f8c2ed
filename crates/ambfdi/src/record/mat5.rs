//! MATLAB level-5 MAT-files (`save -v6`/`-v7`, `scipy.io.savemat`), read: numeric arrays of any
//! class (read as their values, integers unscaled), char arrays, cell arrays of names and 1 x 1
//! structs of channels, compressed (`-v7`) or not, either byte order. The channels are found by
//! [`super::array_layout`]; the fields of a struct are channels named `s.field`, or `field` when the
//! struct is the file's only variable.

use std::io::Read;
use std::path::Path;

use super::IoError;
use super::array_layout::{Array, Channel, Part, channels, char_rows, extract, matrix_names};
use super::source::{Block, Flow, RecordSource};
use super::table::stream_columns;

const MI_INT8: u32 = 1;
const MI_UINT8: u32 = 2;
const MI_INT16: u32 = 3;
const MI_UINT16: u32 = 4;
const MI_INT32: u32 = 5;
const MI_UINT32: u32 = 6;
const MI_SINGLE: u32 = 7;
const MI_DOUBLE: u32 = 9;
const MI_INT64: u32 = 12;
const MI_UINT64: u32 = 13;
const MI_MATRIX: u32 = 14;
const MI_COMPRESSED: u32 = 15;
const MI_UTF8: u32 = 16;
const MI_UTF16: u32 = 17;
const MI_UTF32: u32 = 18;

const MX_CELL: u8 = 1;
const MX_STRUCT: u8 = 2;
const MX_CHAR: u8 = 4;

/// A MATLAB value, as far as records need one.
#[derive(Debug, Clone, PartialEq)]
enum Value {
    /// Real numeric array (dims column-major).
    Numeric { dims: Vec<usize>, data: Vec<f64> },
    /// Char array: its rows as strings.
    Text(Vec<String>),
    /// Cell array, column-major.
    Cell(Vec<Value>),
    /// 1 x 1 struct: its fields.
    Struct(Vec<(String, Value)>),
    /// Anything else (complex, sparse, objects, struct arrays, empty).
    Other,
}

/// Reads the tagged data elements of a byte slice.
struct Cursor<'a> {
    b: &'a [u8],
    pos: usize,
    big: bool,
}

fn err(message: String) -> String {
    message
}

impl<'a> Cursor<'a> {
    fn u32_at(&self, at: usize) -> Result<u32, String> {
        let s = self
            .b
            .get(at..at + 4)
            .ok_or_else(|| err(format!("truncated at byte {at}")))?;
        let a = [s[0], s[1], s[2], s[3]];
        Ok(if self.big {
            u32::from_be_bytes(a)
        } else {
            u32::from_le_bytes(a)
        })
    }

    /// The next element: its type and bytes.
    fn element(&mut self) -> Result<(u32, &'a [u8]), String> {
        let first = self.u32_at(self.pos)?;
        if first >> 16 != 0 {
            // Small data element: type and size in one word, data in the next four bytes.
            let (ty, n) = (first & 0xffff, (first >> 16) as usize);
            if n > 4 {
                return Err(err(format!("bad small element at byte {}", self.pos)));
            }
            let d = self
                .b
                .get(self.pos + 4..self.pos + 4 + n)
                .ok_or_else(|| err(format!("truncated at byte {}", self.pos)))?;
            self.pos += 8;
            return Ok((ty, d));
        }
        let n = self.u32_at(self.pos + 4)? as usize;
        let start = self.pos + 8;
        let d = self
            .b
            .get(start..start + n)
            .ok_or_else(|| err(format!("element at byte {} runs past the end", self.pos)))?;
        // Elements are padded to 8 bytes, except compressed ones.
        self.pos = if first == MI_COMPRESSED {
            start + n
        } else {
            start + n.div_ceil(8) * 8
        };
        Ok((first, d))
    }

    fn done(&self) -> bool {
        self.pos + 8 > self.b.len()
    }
}

/// Numbers of element type `ty` as f64.
fn numbers(ty: u32, d: &[u8], big: bool) -> Result<Vec<f64>, String> {
    macro_rules! conv {
        ($t:ty, $n:expr) => {
            d.chunks_exact($n)
                .map(|c| {
                    let a: [u8; $n] = c.try_into().unwrap_or([0; $n]);
                    (if big {
                        <$t>::from_be_bytes(a)
                    } else {
                        <$t>::from_le_bytes(a)
                    }) as f64
                })
                .collect()
        };
    }
    Ok(match ty {
        MI_INT8 => d.iter().map(|&x| f64::from(x as i8)).collect(),
        MI_UINT8 | MI_UTF8 => d.iter().map(|&x| f64::from(x)).collect(),
        MI_INT16 => conv!(i16, 2),
        MI_UINT16 | MI_UTF16 => conv!(u16, 2),
        MI_INT32 => conv!(i32, 4),
        MI_UINT32 | MI_UTF32 => conv!(u32, 4),
        MI_SINGLE => conv!(f32, 4),
        MI_DOUBLE => conv!(f64, 8),
        MI_INT64 => conv!(i64, 8),
        MI_UINT64 => conv!(u64, 8),
        other => return Err(err(format!("data element of unknown type {other}"))),
    })
}

/// The rows of a char array (`dims` column-major) as trimmed strings.
fn char_data(ty: u32, d: &[u8], dims: &[usize], big: bool) -> Result<Vec<String>, String> {
    let codes: Vec<u32> = if ty == MI_UTF8 {
        String::from_utf8_lossy(d).chars().map(u32::from).collect()
    } else {
        numbers(ty, d, big)?.into_iter().map(|v| v as u32).collect()
    };
    Ok(char_rows(&codes, dims))
}

/// Parse one miMATRIX element's contents; returns its name and value.
fn matrix(d: &[u8], big: bool) -> Result<(String, Value), String> {
    if d.is_empty() {
        return Ok((String::new(), Value::Other));
    }
    let mut c = Cursor { b: d, pos: 0, big };
    let (_, flags) = c.element()?;
    let word = Cursor {
        b: flags,
        pos: 0,
        big,
    }
    .u32_at(0)?;
    let class = (word & 0xff) as u8;
    let complex = word & 0x0800 != 0;
    let (_, dims_b) = c.element()?;
    let dims: Vec<usize> = numbers(MI_INT32, dims_b, big)?
        .into_iter()
        .map(|v| v.max(0.0) as usize)
        .collect();
    let (_, name_b) = c.element()?;
    let name = String::from_utf8_lossy(name_b).into_owned();
    let count: usize = dims.iter().product();
    let value = match class {
        MX_CELL => {
            let mut items = Vec::with_capacity(count);
            for _ in 0..count {
                let (ty, e) = c.element()?;
                items.push(if ty == MI_MATRIX {
                    matrix(e, big)?.1
                } else {
                    Value::Other
                });
            }
            Value::Cell(items)
        }
        MX_STRUCT => {
            let (_, len_b) = c.element()?;
            let len = numbers(MI_INT32, len_b, big)?
                .first()
                .copied()
                .unwrap_or(0.0) as usize;
            let (_, names_b) = c.element()?;
            let fields: Vec<String> = if len == 0 {
                Vec::new()
            } else {
                names_b
                    .chunks(len)
                    .map(|n| {
                        String::from_utf8_lossy(n)
                            .trim_end_matches('\0')
                            .to_string()
                    })
                    .collect()
            };
            if count != 1 {
                return Ok((name, Value::Other));
            }
            let mut out = Vec::with_capacity(fields.len());
            for f in fields {
                let (ty, e) = c.element()?;
                let v = if ty == MI_MATRIX {
                    matrix(e, big)?.1
                } else {
                    Value::Other
                };
                out.push((f, v));
            }
            Value::Struct(out)
        }
        MX_CHAR => {
            let (ty, e) = c.element()?;
            Value::Text(char_data(ty, e, &dims, big)?)
        }
        6..=15 if !complex => {
            let (ty, e) = c.element()?;
            let data = numbers(ty, e, big)?;
            if data.len() != count {
                return Err(err(format!(
                    "`{name}` holds {} values for its {count} elements",
                    data.len()
                )));
            }
            Value::Numeric { dims, data }
        }
        _ => Value::Other,
    };
    Ok((name, value))
}

/// The variables of a level-5 MAT-file's bytes.
fn variables(bytes: &[u8]) -> Result<Vec<(String, Value)>, String> {
    if bytes.len() < 128 {
        return Err("too short for a MAT-file header".into());
    }
    let big = match &bytes[126..128] {
        b"IM" => false,
        b"MI" => true,
        _ => return Err("not a level-5 MAT-file (no endian indicator at byte 126)".into()),
    };
    let mut c = Cursor {
        b: &bytes[128..],
        pos: 0,
        big,
    };
    let mut out = Vec::new();
    while !c.done() {
        let (ty, d) = c.element()?;
        let owned;
        let body: &[u8] = if ty == MI_COMPRESSED {
            let mut z = flate2::read::ZlibDecoder::new(d);
            let mut buf = Vec::new();
            z.read_to_end(&mut buf)
                .map_err(|e| format!("a compressed variable does not inflate: {e}"))?;
            owned = buf;
            &owned
        } else if ty == MI_MATRIX {
            out.push(matrix(d, big)?);
            continue;
        } else {
            continue;
        };
        let mut inner = Cursor {
            b: body,
            pos: 0,
            big,
        };
        while !inner.done() {
            let (ty, d) = inner.element()?;
            if ty == MI_MATRIX {
                out.push(matrix(d, big)?);
            }
        }
    }
    Ok(out)
}

/// Names in a value: the rows of a char array or the strings of a cell array.
fn names_of(v: &Value) -> Option<Vec<String>> {
    match v {
        Value::Text(rows) if rows.len() > 1 => Some(rows.clone()),
        Value::Cell(items) => items
            .iter()
            .map(|i| match i {
                Value::Text(r) if r.len() == 1 => Some(r[0].clone()),
                _ => None,
            })
            .collect(),
        _ => None,
    }
}

/// Whether a file is a MATLAB v7.3 MAT-file (HDF5 inside; its header says so).
pub fn is_mat73(path: &Path) -> bool {
    let mut head = [0u8; 20];
    std::fs::File::open(path)
        .and_then(|mut f| f.read_exact(&mut head))
        .is_ok()
        && head.starts_with(b"MATLAB 7.3 MAT-file")
}

/// A level-5 MAT-file opened for reading (held in memory).
pub struct Mat5Source {
    name: String,
    columns: Vec<String>,
    data: Vec<Vec<f64>>,
    rows: usize,
}

/// Numeric arrays and name lists of a file's variables, flattened (struct fields first level).
fn flatten(vars: Vec<(String, Value)>) -> (Vec<Array>, Vec<Vec<f64>>) {
    let sole = vars.len() == 1;
    let mut items: Vec<(String, Value)> = Vec::new();
    for (n, v) in vars {
        match v {
            Value::Struct(fields) => {
                for (f, fv) in fields {
                    items.push((if sole { f } else { format!("{n}.{f}") }, fv));
                }
            }
            other => items.push((n, other)),
        }
    }
    let name_lists: Vec<(String, Vec<String>)> = items
        .iter()
        .filter_map(|(n, v)| names_of(v).map(|l| (n.clone(), l)))
        .collect();
    let mut arrays = Vec::new();
    let mut data = Vec::new();
    for (n, v) in items {
        if let Value::Numeric { dims, data: d } = v {
            let names = matrix_names(&n, &dims, &name_lists);
            arrays.push(Array {
                name: n,
                dims,
                names,
            });
            data.push(d);
        }
    }
    (arrays, data)
}

impl Mat5Source {
    /// Open a level-5 MAT-file.
    ///
    /// # Errors
    /// [`IoError`] for a missing file, a file that does not parse, or one without channels.
    pub fn open(path: &Path) -> Result<Self, IoError> {
        let name = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|source| IoError::Os {
            path: name.clone(),
            source,
        })?;
        Self::from_bytes(&name, &bytes)
    }

    /// Read a level-5 MAT-file from its bytes; `name` names it in messages.
    ///
    /// # Errors
    /// As [`Mat5Source::open`].
    pub fn from_bytes(name: &str, bytes: &[u8]) -> Result<Self, IoError> {
        let vars = variables(bytes).map_err(|message| IoError::Content {
            path: name.to_string(),
            message: format!("not a readable level-5 MAT-file: {message}"),
        })?;
        let (arrays, mut values) = flatten(vars);
        let (chans, rows) = channels(name, &arrays)?;
        let data = chans
            .iter()
            .map(|c: &Channel| match c.part {
                Part::Whole => std::mem::take(&mut values[c.array]),
                part => extract(&values[c.array], &arrays[c.array].dims, part),
            })
            .collect();
        Ok(Mat5Source {
            name: name.to_string(),
            columns: chans.into_iter().map(|c| c.name).collect(),
            data,
            rows,
        })
    }
}

impl RecordSource for Mat5Source {
    fn name(&self) -> &str {
        &self.name
    }

    fn columns(&self) -> &[String] {
        &self.columns
    }

    fn stream(
        &mut self,
        columns: &[usize],
        f: &mut dyn FnMut(Block<'_>) -> Result<Flow, IoError>,
    ) -> Result<u64, IoError> {
        let names: Vec<&str> = columns.iter().map(|&c| self.columns[c].as_str()).collect();
        let data: Vec<&[f64]> = columns.iter().map(|&c| self.data[c].as_slice()).collect();
        stream_columns(&self.name, &names, &data, self.rows, f)
    }
}
