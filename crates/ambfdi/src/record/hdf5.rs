//! HDF5 records (`.h5`, `.hdf5`) and MATLAB v7.3 MAT-files (HDF5 inside), read with the pure-Rust
//! `hdf5-pure`. Datasets are found in the root and its groups (not `#refs#`/`#subsystem#`), named
//! by their path (`g/z1`; in a v7.3 file a struct's fields are `s.z1`, or `z1` when the struct is
//! the only variable). The channels are found by [`super::array_layout`]: one dataset per channel, or a
//! 2-D dataset with its channel names in an attribute (`channel_names`, `names`, `labels`,
//! `channels` or `columns`) or in a string dataset / MATLAB cell or char array (`X_names`,
//! `names`, ...). A root attribute `channels` (as ambfdi writes) gives the channel order.
//! Datasets are read when streamed, only those of the selected channels.

use std::collections::HashMap;
use std::path::Path;

use hdf5_pure::{AttrValue, DType, Dataset, File, Group, Object};

use super::IoError;
use super::array_layout::{Array, Channel, Part, channels, char_rows, extract, matrix_names};
use super::source::{Block, Flow, RecordSource};
use super::table::stream_columns;

/// The attribute names that may hold a 2-D dataset's channel names.
const NAME_ATTRS: [&str; 5] = ["channel_names", "names", "labels", "channels", "columns"];

/// An HDF5 or v7.3 MAT-file opened for reading.
pub struct Hdf5Source {
    name: String,
    file: File,
    /// Dataset path of each array.
    paths: Vec<String>,
    arrays: Vec<Array>,
    chans: Vec<Channel>,
    columns: Vec<String>,
    rows: usize,
}

fn h5(name: &str, e: hdf5_pure::Error) -> IoError {
    IoError::Content {
        path: name.to_string(),
        message: format!("HDF5: {e}"),
    }
}

fn numeric(d: &DType) -> bool {
    matches!(
        d,
        DType::F32
            | DType::F64
            | DType::I8
            | DType::I16
            | DType::I32
            | DType::I64
            | DType::U8
            | DType::U16
            | DType::U32
            | DType::U64
    )
}

/// The MATLAB class of an object, from its `MATLAB_class` attribute.
fn matlab_class(attrs: &HashMap<String, AttrValue>) -> Option<String> {
    attrs
        .get("MATLAB_class")
        .and_then(|a| a.as_str())
        .map(String::from)
}

/// Strings held by an attribute.
fn attr_strings(a: &AttrValue) -> Option<Vec<String>> {
    if let Some(s) = a.as_strings() {
        return Some(s.to_vec());
    }
    a.as_str().map(|s| vec![s.to_string()])
}

/// The rows of a MATLAB char dataset (uint16 codes, HDF5 shape reversed).
fn matlab_text(ds: &Dataset) -> Result<Vec<String>, hdf5_pure::Error> {
    let shape = ds.shape()?;
    let dims: Vec<usize> = shape.iter().rev().map(|&d| d as usize).collect();
    let codes: Vec<u32> = ds.read_u32()?;
    Ok(char_rows(&codes, &dims))
}

/// Names held by a dataset: strings, a MATLAB char array or a MATLAB cell array of char arrays.
fn dataset_names(ds: &Dataset, class: Option<&str>) -> Option<Vec<String>> {
    match (ds.dtype().ok()?, class) {
        (DType::String | DType::VariableLengthString, _) => ds.read_string().ok(),
        (_, Some("char")) => matlab_text(ds).ok().filter(|r| r.len() > 1),
        (DType::ObjectReference, Some("cell")) => ds
            .dereference()
            .ok()?
            .into_iter()
            .map(|o| match o {
                Object::Dataset(d) => matlab_text(&d).ok().and_then(|r| r.into_iter().next()),
                _ => None,
            })
            .collect(),
        _ => None,
    }
}

/// What a walk of the file found.
#[derive(Default)]
struct Found {
    /// Numeric datasets: path, dimensions (column-major) and names from an attribute.
    arrays: Vec<(String, Vec<usize>, Option<Vec<String>>)>,
    lists: Vec<(String, Vec<String>)>,
}

fn walk(group: &Group, prefix: &str, sep: &str, found: &mut Found) -> Result<(), hdf5_pure::Error> {
    for (name, ds) in group.iter_datasets()? {
        let attrs = ds.attrs()?;
        let class = matlab_class(&attrs);
        let path = format!("{prefix}{name}");
        let dtype = ds.dtype()?;
        if numeric(&dtype) && class.as_deref() != Some("char") {
            let dims: Vec<usize> = ds.shape()?.iter().rev().map(|&d| d as usize).collect();
            let names = NAME_ATTRS
                .iter()
                .find_map(|k| attrs.get(*k).and_then(attr_strings));
            found.arrays.push((path, dims, names));
        } else if let Some(l) = dataset_names(&ds, class.as_deref()) {
            found.lists.push((path, l));
        }
    }
    for (name, g) in group.iter_groups()? {
        if name.starts_with('#') {
            continue;
        }
        walk(&g, &format!("{prefix}{name}{sep}"), sep, found)?;
    }
    Ok(())
}

impl Hdf5Source {
    /// Open an HDF5 file or a v7.3 MAT-file.
    ///
    /// # Errors
    /// [`IoError`] for a missing or unreadable file, or one without channels.
    pub fn open(path: &Path) -> Result<Self, IoError> {
        let name = path.display().to_string();
        if !path.exists() {
            return Err(IoError::Os {
                path: name,
                source: std::io::Error::from(std::io::ErrorKind::NotFound),
            });
        }
        let file = File::open(path).map_err(|e| h5(&name, e))?;
        let root = file.root();
        let mat = super::mat5::is_mat73(path);
        let root_ds = root.datasets().map_err(|e| h5(&name, e))?;
        let root_groups: Vec<String> = root
            .groups()
            .map_err(|e| h5(&name, e))?
            .into_iter()
            .filter(|g| !g.starts_with('#'))
            .collect();
        let mut found = Found::default();
        if mat && root_ds.is_empty() && root_groups.len() == 1 {
            // A struct as the only variable: its fields are the channels.
            let g = root.group(&root_groups[0]).map_err(|e| h5(&name, e))?;
            walk(&g, "", ".", &mut found).map_err(|e| h5(&name, e))?;
        } else {
            walk(&root, "", if mat { "." } else { "/" }, &mut found).map_err(|e| h5(&name, e))?;
        }
        let order: Option<Vec<String>> = root
            .attrs()
            .ok()
            .and_then(|a| a.get("channels").and_then(attr_strings));
        let mut paths = Vec::new();
        let mut arrays = Vec::new();
        for (p, dims, names) in found.arrays {
            let names = names.or_else(|| matrix_names(&p, &dims, &found.lists));
            paths.push(p.clone());
            arrays.push(Array {
                name: p,
                dims,
                names,
            });
        }
        let (mut chans, rows) = channels(&name, &arrays)?;
        if let Some(order) = order {
            let pos = |c: &Channel| {
                order
                    .iter()
                    .position(|o| *o == c.name)
                    .unwrap_or(usize::MAX)
            };
            chans.sort_by_key(|c| (c.name != "t", pos(c)));
        }
        Ok(Hdf5Source {
            columns: chans.iter().map(|c| c.name.clone()).collect(),
            name,
            file,
            paths,
            arrays,
            chans,
            rows,
        })
    }
}

impl RecordSource for Hdf5Source {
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
        let mut loaded: HashMap<usize, Vec<f64>> = HashMap::new();
        let mut data: Vec<Vec<f64>> = Vec::with_capacity(columns.len());
        for (k, &c) in columns.iter().enumerate() {
            let ch = &self.chans[c];
            if let std::collections::hash_map::Entry::Vacant(e) = loaded.entry(ch.array) {
                let ds = self
                    .file
                    .dataset(&self.paths[ch.array])
                    .map_err(|e| h5(&self.name, e))?;
                e.insert(ds.read_f64().map_err(|e| h5(&self.name, e))?);
            }
            // The dataset's last use among the selected channels takes it without a copy.
            let last = !columns[k + 1..]
                .iter()
                .any(|&o| self.chans[o].array == ch.array);
            data.push(match (ch.part, last) {
                (Part::Whole, true) => loaded.remove(&ch.array).unwrap_or_default(),
                (part, _) => extract(&loaded[&ch.array], &self.arrays[ch.array].dims, part),
            });
        }
        let names: Vec<&str> = columns.iter().map(|&c| self.columns[c].as_str()).collect();
        let slices: Vec<&[f64]> = data.iter().map(Vec::as_slice).collect();
        stream_columns(&self.name, &names, &slices, self.rows, f)
    }
}
