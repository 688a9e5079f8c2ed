//! Which arrays of a MATLAB or HDF5 file are channels: the layouts the binary readers share.
//!
//! * one numeric vector per channel (`N x 1`, `1 x N` or one-dimensional), named by its variable
//!   or dataset;
//! * one 2-D matrix whose other dimension counts the channels, named by a list of names (a cell
//!   or char array, a string dataset or a `names` attribute) or, without one, `X_1`, `X_2`, ...
//!   along its shorter dimension.
//!
//! The channels are the arrays of the length of the time vector `t` when there is one, else of
//! the most common length; scalars and arrays of other lengths are not channels. `t` comes first.

use super::IoError;

/// A numeric array of a file, its dimensions in column-major (MATLAB) order: element
/// `(i, j)` of a 2-D array is at `i + j * dims[0]`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Array {
    /// Variable or dataset name.
    pub name: String,
    /// Dimensions, column-major.
    pub dims: Vec<usize>,
    /// Channel names found for it (a matrix's names), if any.
    pub names: Option<Vec<String>>,
}

/// Where one channel is in its array.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Part {
    /// The whole (vector) array.
    Whole,
    /// Column `j` of a 2-D array (contiguous).
    Col(usize),
    /// Row `i` of a 2-D array (strided).
    Row(usize),
}

/// A channel: its name, its array (index) and its place in it.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Channel {
    /// Column name.
    pub name: String,
    /// Index into the arrays.
    pub array: usize,
    /// Place in the array.
    pub part: Part,
}

/// The two dimensions of a 2-D array with every other dimension 1, or `None`.
fn matrix_dims(dims: &[usize]) -> Option<(usize, usize)> {
    let big: Vec<usize> = dims.iter().copied().filter(|&d| d > 1).collect();
    if big.len() != 2 || dims.len() < 2 {
        return None;
    }
    // Column-major: the first two non-singleton dimensions are rows and columns.
    Some((big[0], big[1]))
}

fn is_vector(dims: &[usize]) -> Option<usize> {
    let n: usize = dims.iter().product();
    (n > 1 && dims.iter().filter(|&&d| d > 1).count() == 1).then_some(n)
}

/// The channels of a file's arrays and the rows they share.
///
/// # Errors
/// [`IoError::Content`] for a file without a channel, repeated channel names, or a names list
/// that fits no dimension of its matrix.
pub(crate) fn channels(file: &str, arrays: &[Array]) -> Result<(Vec<Channel>, usize), IoError> {
    let bad = |message: String| IoError::Content {
        path: file.to_string(),
        message,
    };
    let mut all: Vec<(Channel, usize)> = Vec::new();
    for (a, arr) in arrays.iter().enumerate() {
        if let Some(n) = is_vector(&arr.dims) {
            all.push((
                Channel {
                    name: arr.name.clone(),
                    array: a,
                    part: Part::Whole,
                },
                n,
            ));
            continue;
        }
        let Some((r, c)) = matrix_dims(&arr.dims) else {
            continue;
        };
        let by_cols = match &arr.names {
            Some(names) if names.len() == c && (names.len() != r || r > c) => true,
            Some(names) if names.len() == r => false,
            Some(names) => {
                return Err(bad(format!(
                    "`{}` is {r} x {c} but its names list {} channels",
                    arr.name,
                    names.len()
                )));
            }
            None => r >= c,
        };
        let (count, len) = if by_cols { (c, r) } else { (r, c) };
        for k in 0..count {
            let name = match &arr.names {
                Some(n) => n[k].trim().to_string(),
                None => format!("{}_{}", arr.name, k + 1),
            };
            let part = if by_cols { Part::Col(k) } else { Part::Row(k) };
            all.push((
                Channel {
                    name,
                    array: a,
                    part,
                },
                len,
            ));
        }
    }
    let rows = match all.iter().find(|(c, _)| c.name == "t") {
        Some((_, n)) => *n,
        None => {
            let mut counts: Vec<(usize, usize)> = Vec::new();
            for (_, n) in &all {
                match counts.iter_mut().find(|(m, _)| m == n) {
                    Some(e) => e.1 += 1,
                    None => counts.push((*n, 1)),
                }
            }
            let best = counts.iter().map(|(_, k)| *k).max().unwrap_or(0);
            match counts.iter().find(|(_, k)| *k == best) {
                Some((n, _)) => *n,
                None => {
                    return Err(bad(
                        "no channel: the file holds no numeric vector or matrix of more than one value".into(),
                    ));
                }
            }
        }
    };
    let mut out: Vec<Channel> = Vec::new();
    for (c, n) in all {
        if n != rows {
            continue;
        }
        if c.name.is_empty() {
            return Err(bad(format!(
                "a channel of `{}` has an empty name",
                arrays[c.array].name
            )));
        }
        if out.iter().any(|o| o.name == c.name) {
            return Err(bad(format!("channel `{}` appears twice", c.name)));
        }
        out.push(c);
    }
    if let Some(i) = out.iter().position(|c| c.name == "t") {
        let t = out.remove(i);
        out.insert(0, t);
    }
    Ok((out, rows))
}

/// The rows of a char array (`dims` column-major, character codes) as strings without their
/// trailing blanks.
pub(crate) fn char_rows(codes: &[u32], dims: &[usize]) -> Vec<String> {
    let rows = dims.first().copied().unwrap_or(0);
    if rows == 0 {
        return Vec::new();
    }
    let cols = codes.len() / rows;
    (0..rows)
        .map(|i| {
            (0..cols)
                .filter_map(|j| char::from_u32(codes[i + j * rows]))
                .collect::<String>()
                .trim_end_matches([' ', '\0'])
                .to_string()
        })
        .collect()
}

/// One channel's values out of its array's column-major data.
pub(crate) fn extract(data: &[f64], dims: &[usize], part: Part) -> Vec<f64> {
    match part {
        Part::Whole => data.to_vec(),
        Part::Col(j) => {
            let (r, _) = matrix_dims(dims).unwrap_or((data.len(), 1));
            data[j * r..(j + 1) * r].to_vec()
        }
        Part::Row(i) => {
            let (r, c) = matrix_dims(dims).unwrap_or((1, data.len()));
            (0..c).map(|j| data[i + j * r]).collect()
        }
    }
}

/// The names list of matrix `name`: `<name>_names`, else `names`, `labels`, `channels`,
/// `channel_names`, else the only list whose length fits one of its dimensions.
pub(crate) fn matrix_names(
    name: &str,
    dims: &[usize],
    lists: &[(String, Vec<String>)],
) -> Option<Vec<String>> {
    if dims.iter().filter(|&&d| d > 1).count() != 2 {
        return None;
    }
    let fits = |l: &Vec<String>| dims.contains(&l.len());
    let own = format!("{name}_names");
    for key in [own.as_str(), "names", "labels", "channels", "channel_names"] {
        if let Some((_, l)) = lists.iter().find(|(n, l)| n == key && fits(l)) {
            return Some(l.clone());
        }
    }
    let fitting: Vec<&Vec<String>> = lists.iter().map(|(_, l)| l).filter(|l| fits(l)).collect();
    (fitting.len() == 1).then(|| fitting[0].clone())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arr(name: &str, dims: &[usize], names: Option<&[&str]>) -> Array {
        Array {
            name: name.into(),
            dims: dims.to_vec(),
            names: names.map(|n| n.iter().map(|s| s.to_string()).collect()),
        }
    }

    #[test]
    fn vectors_of_the_time_length_are_channels_and_t_comes_first() {
        let a = [
            arr("z1", &[5, 1], None),
            arr("gain", &[1, 1], None),
            arr("t", &[1, 5], None),
            arr("cal", &[3, 1], None),
        ];
        let (ch, rows) = channels("f", &a).unwrap();
        assert_eq!(rows, 5);
        let names: Vec<&str> = ch.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["t", "z1"]);
    }

    #[test]
    fn a_matrix_is_split_by_its_names_or_its_shorter_dimension() {
        let a = [arr("X", &[3, 4], Some(&["t", "a", "b"]))];
        let (ch, rows) = channels("f", &a).unwrap();
        assert_eq!((rows, ch.len(), ch[1].part), (4, 3, Part::Row(1)));
        let data: Vec<f64> = (0..12).map(f64::from).collect();
        assert_eq!(extract(&data, &[3, 4], Part::Row(1)), [1.0, 4.0, 7.0, 10.0]);
        assert_eq!(extract(&data, &[3, 4], Part::Col(1)), [3.0, 4.0, 5.0]);
        let (ch, rows) = channels("f", &[arr("Y", &[6, 2], None)]).unwrap();
        assert_eq!((rows, ch[1].name.as_str()), (6, "Y_2"));
        assert!(channels("f", &[arr("X", &[3, 4], Some(&["a", "b"]))]).is_err());
    }
}
