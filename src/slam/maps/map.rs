//! Maps for the simulator: point landmarks and the waypoints the vehicle
//! follows. Read from a MATLAB 5 `.mat` file (variables `lm`, `wp`, 2×N, as
//! in Bailey & Nieto's simulator), from two CSV files (header `x,y`), or the
//! project's own built-in map.

use crate::error::{Error, Result};
use nalgebra::Vector2;
use std::path::{Path, PathBuf};

/// Point landmarks and a waypoint loop.
#[derive(Debug, Clone, PartialEq)]
pub struct Map {
    /// Landmark positions (m); a landmark's index is its id.
    pub landmarks: Vec<Vector2<f64>>,
    /// Waypoints (m) in the order the vehicle visits them.
    pub waypoints: Vec<Vector2<f64>>,
}

/// Waypoints of the built-in map, `(x, y)` in metres.
///
/// Generated once (and rounded to 0.1 m) from the project's own closed curve
/// `c + r(θ) [cos θ, sin θ]`, `r(θ) = 92 (1 + 0.22 cos 2θ + 0.07 sin 3θ +
/// 0.08 cos(θ + 0.3))`, `θ` from `-π/2`, centred so that the curve passes
/// through the origin heading roughly +x; 17 points at equal arc length
/// (curve length ≈ 612 m), the last one the origin, so one loop ends where
/// the vehicle starts.
#[rustfmt::skip]
const BUILTIN_WAYPOINTS: [[f64; 2]; 17] = [
    [35.7, 2.7], [69.3, 15.5], [97.8, 37.2], [116.3, 67.8], [118.6, 103.3],
    [101.4, 134.4], [70.1, 151.2], [34.4, 151.6], [-0.7, 143.4], [-36.5, 146.5],
    [-71.7, 141.2], [-98.5, 118.1], [-105.6, 83.4], [-92.4, 50.3], [-66.5, 25.6],
    [-34.8, 8.6], [0.0, 0.0],
];

/// Landmarks of the built-in map, `(x, y)` in metres: 35 points spread
/// along the same curve (arc position `L (j + 0.37)/35 + 4 sin 2.3j`),
/// offset along the normal by `3 + 12 frac(0.618 j + 0.21)` metres,
/// alternately left and right, so each lies 3–15 m from the path.
#[rustfmt::skip]
const BUILTIN_LANDMARKS: [[f64; 2]; 35] = [
    [6.6, 5.1], [28.9, -11.8], [35.2, 11.2], [61.2, 7.3], [68.1, 27.7],
    [88.7, 20.2], [91.5, 51.4], [117.5, 47.9], [111.9, 69.9], [132.2, 91.3],
    [111.4, 99.9], [114.3, 123.0], [92.4, 128.4], [93.7, 147.9], [65.4, 138.6],
    [53.4, 162.0], [39.8, 148.2], [12.2, 158.0], [5.5, 137.2], [-12.5, 158.1],
    [-36.9, 136.7], [-46.6, 151.9], [-64.1, 130.6], [-89.2, 140.4], [-90.1, 123.7],
    [-114.8, 107.1], [-99.7, 90.7], [-117.6, 72.4], [-86.9, 58.6], [-91.7, 41.9],
    [-66.5, 40.6], [-60.3, 12.8], [-40.8, 27.6], [-29.1, -4.3], [-8.6, 6.9],
];

fn to_points(a: &[[f64; 2]]) -> Vec<Vector2<f64>> {
    a.iter().map(|p| Vector2::new(p[0], p[1])).collect()
}

impl Map {
    /// A map from landmarks and waypoints; errors when there is no waypoint
    /// or a coordinate is not finite.
    ///
    /// ```
    /// use metapf::slam::maps::map::Map;
    /// use nalgebra::Vector2;
    /// let m = Map::new(vec![Vector2::new(5.0, 3.0)], vec![Vector2::new(10.0, 0.0)])?;
    /// assert_eq!(m.landmarks.len(), 1);
    /// assert!(Map::new(vec![], vec![]).is_err());
    /// # Ok::<(), metapf::Error>(())
    /// ```
    pub fn new(landmarks: Vec<Vector2<f64>>, waypoints: Vec<Vector2<f64>>) -> Result<Map> {
        if waypoints.is_empty() {
            return Err(Error::config(
                "map.waypoints",
                "at least one waypoint is needed",
            ));
        }
        for (name, pts) in [("map.landmarks", &landmarks), ("map.waypoints", &waypoints)] {
            if let Some(i) = pts
                .iter()
                .position(|p| !(p.x.is_finite() && p.y.is_finite()))
            {
                return Err(Error::config(
                    format!("{name}[{i}]"),
                    "coordinate is not finite",
                ));
            }
        }
        Ok(Map {
            landmarks,
            waypoints,
        })
    }

    /// The project's own default map: 35 landmarks and 17 waypoints on a
    /// smooth loop of about 607 m (waypoint polygon) starting and ending at
    /// the origin. See the source for how the numbers were made.
    ///
    /// ```
    /// let m = metapf::slam::maps::map::Map::builtin();
    /// assert_eq!((m.landmarks.len(), m.waypoints.len()), (35, 17));
    /// ```
    pub fn builtin() -> Map {
        Map {
            landmarks: to_points(&BUILTIN_LANDMARKS),
            waypoints: to_points(&BUILTIN_WAYPOINTS),
        }
    }

    /// Without the `matfile` feature: an error saying so.
    #[cfg(not(feature = "matfile"))]
    pub fn from_mat(path: &Path) -> Result<Map> {
        Err(Error::file(
            path.display().to_string(),
            "reading a `.mat` map needs metapf's `matfile` feature",
        ))
    }

    /// Reads a MATLAB 5 `.mat` file holding the real numeric variables `lm`
    /// (2×N landmarks, one per column) and `wp` (2×M waypoints).
    #[cfg(feature = "matfile")]
    pub fn from_mat(path: &Path) -> Result<Map> {
        let ferr = |reason: String| Error::file(path.display().to_string(), reason);
        if path.is_dir() {
            return Err(ferr("is a directory, expected a .mat file".into()));
        }
        let bytes = std::fs::read(path).map_err(|e| ferr(format!("cannot open: {e}")))?;
        let len = bytes.len();
        let elements = check_mat_layout(&bytes).map_err(ferr)?;
        let mat = matfile::MatFile::parse(std::io::Cursor::new(bytes))
            .map_err(|e| ferr(format!("not a readable MATLAB 5 .mat file: {e}")))?;
        let var = |name: &str| -> Result<Vec<Vector2<f64>>> {
            let Some(a) = mat.find_by_name(name) else {
                let found: Vec<&str> = mat.arrays().iter().map(|a| a.name()).collect();
                // every element is whole (the layout check passed): a file cut
                // exactly between two variables looks like this
                return Err(ferr(format!(
                    "variable `{name}` not found (expected a 2×N matrix): the file ends at byte {len} \
                     after {elements} whole data element(s) holding the numeric variables {found:?}; \
                     it looks truncated (cut between two variables) unless it was saved without `{name}`"
                )));
            };
            let size = a.size();
            if size.len() != 2 || size[0] != 2 {
                let shown: Vec<String> = size.iter().map(|d| d.to_string()).collect();
                return Err(ferr(format!(
                    "variable `{name}` is {}, expected 2×N",
                    shown.join("×")
                )));
            }
            let real: Vec<f64> = match a.data() {
                matfile::NumericData::Double { real, imag: None } => real.clone(),
                matfile::NumericData::Single { real, imag: None } => {
                    real.iter().map(|&v| f64::from(v)).collect()
                }
                other => {
                    return Err(ferr(format!(
                        "variable `{name}` must be a real double (or single) matrix, got {}",
                        numeric_kind(other)
                    )));
                }
            };
            // Column-major: column j is (real[2j], real[2j+1]).
            let pts: Vec<Vector2<f64>> = real
                .chunks_exact(2)
                .map(|c| Vector2::new(c[0], c[1]))
                .collect();
            if let Some(j) = pts
                .iter()
                .position(|p| !(p.x.is_finite() && p.y.is_finite()))
            {
                return Err(ferr(format!(
                    "variable `{name}` column {} is not finite",
                    j + 1
                )));
            }
            Ok(pts)
        };
        let (lm, wp) = (var("lm")?, var("wp")?);
        if wp.is_empty() {
            return Err(ferr(
                "variable `wp` is empty, expected at least one waypoint".into(),
            ));
        }
        Ok(Map {
            landmarks: lm,
            waypoints: wp,
        })
    }

    /// Reads two CSV files with header `x,y` and one point per line.
    pub fn from_csv(landmarks: &Path, waypoints: &Path) -> Result<Map> {
        let lm = read_csv_points(landmarks)?;
        let wp = read_csv_points(waypoints)?;
        if wp.is_empty() {
            return Err(Error::file(
                waypoints.display().to_string(),
                "no waypoints (no data rows)",
            ));
        }
        Ok(Map {
            landmarks: lm,
            waypoints: wp,
        })
    }

    /// Reads a map by file name: `*.mat` with [`Map::from_mat`], or
    /// `NAME_landmarks.csv` with [`Map::from_csv`] and `NAME_waypoints.csv`
    /// beside it.
    pub fn load(path: &Path) -> Result<Map> {
        if path.is_dir() {
            return Err(Error::file(
                path.display().to_string(),
                "is a directory, expected a map file (`.mat`, or `NAME_landmarks.csv` with `NAME_waypoints.csv` beside it)",
            ));
        }
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        let lower = name.to_ascii_lowercase();
        if lower.ends_with(".mat") {
            return Map::from_mat(path);
        }
        if let Some(stem) = name.strip_suffix("_landmarks.csv") {
            let wp: PathBuf = path.with_file_name(format!("{stem}_waypoints.csv"));
            return Map::from_csv(path, &wp);
        }
        Err(Error::file(
            path.display().to_string(),
            "unknown map format: expected a `.mat` file or `NAME_landmarks.csv` (with `NAME_waypoints.csv` beside it)",
        ))
    }
}

/// Bytes of the MATLAB 5 header.
#[cfg(feature = "matfile")]
const MAT_HEADER: usize = 128;

/// Walks the top-level data elements of a MATLAB 5 file (128-byte header,
/// then elements of an 8-byte tag — type, byte count — and their data,
/// padded to 8 bytes unless compressed; or a "small" element packed into 8
/// bytes) and says where the file is cut short, if it is: the `matfile`
/// parser stops silently at a truncated element, which then reads as a
/// missing variable. Returns the number of (whole) data elements.
#[cfg(feature = "matfile")]
fn check_mat_layout(bytes: &[u8]) -> std::result::Result<usize, String> {
    if bytes.is_empty() {
        return Err("empty file (0 bytes), expected a MATLAB 5 .mat file".into());
    }
    if bytes.len() < MAT_HEADER {
        return Err(format!(
            "truncated: {} bytes, shorter than the {MAT_HEADER}-byte MATLAB 5 header",
            bytes.len()
        ));
    }
    let little = match &bytes[126..128] {
        b"IM" => true,
        b"MI" => false,
        _ => return Err("not a MATLAB 5 .mat file (no endian mark at bytes 126-127)".into()),
    };
    let word = |at: usize| {
        let b = [bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]];
        if little {
            u32::from_le_bytes(b)
        } else {
            u32::from_be_bytes(b)
        }
    };
    let mut at = MAT_HEADER;
    let mut element = 1;
    while at < bytes.len() {
        let left = bytes.len() - at;
        if left < 8 {
            return Err(format!(
                "truncated: data element {element} at byte {at} has {left} of its 8 tag bytes"
            ));
        }
        let tag = word(at);
        let size = if tag >> 16 != 0 {
            0 // small element: the data is in the tag's 8 bytes
        } else {
            word(at + 4) as usize
        };
        if size > left - 8 {
            return Err(format!(
                "truncated: data element {element} at byte {at} declares {size} bytes of data, \
                 only {} are left in the file",
                left - 8
            ));
        }
        // miCOMPRESSED (15) elements are not padded
        let padded = if tag == 15 {
            size
        } else {
            size.div_ceil(8) * 8
        };
        at += 8 + padded.min(left - 8);
        element += 1;
    }
    Ok(element - 1)
}

#[cfg(feature = "matfile")]
fn numeric_kind(d: &matfile::NumericData) -> &'static str {
    use matfile::NumericData as N;
    match d {
        N::Double { imag: Some(_), .. } | N::Single { imag: Some(_), .. } => "a complex matrix",
        N::Int8 { .. } | N::UInt8 { .. } | N::Int16 { .. } | N::UInt16 { .. } => {
            "an integer matrix"
        }
        N::Int32 { .. } | N::UInt32 { .. } | N::Int64 { .. } | N::UInt64 { .. } => {
            "an integer matrix"
        }
        N::Double { .. } | N::Single { .. } => "a real matrix",
    }
}

/// Reads `x,y` points from a CSV file with that header; errors name the file
/// and the line.
#[cfg(not(feature = "csv"))]
fn read_csv_points(path: &Path) -> Result<Vec<Vector2<f64>>> {
    Err(Error::file(
        path.display().to_string(),
        "reading a CSV map needs metapf's `csv` feature",
    ))
}

#[cfg(feature = "csv")]
fn read_csv_points(path: &Path) -> Result<Vec<Vector2<f64>>> {
    let p = path.display().to_string();
    let file = std::fs::File::open(path).map_err(|e| Error::file_caused(&p, "cannot open", e))?;
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_reader(file);
    let header = rdr
        .headers()
        .map_err(|e| Error::file(&p, format!("line 1: {e}")))?
        .clone();
    let names: Vec<String> = header.iter().map(|h| h.to_ascii_lowercase()).collect();
    if names != ["x", "y"] {
        return Err(Error::file(
            &p,
            format!(
                "line 1: header is `{}`, expected `x,y`",
                header.iter().collect::<Vec<_>>().join(",")
            ),
        ));
    }
    let mut pts = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map(|pos| pos.line()).unwrap_or(0);
            Error::file(&p, format!("line {line}: {e}"))
        })?;
        let line = rec.position().map(|pos| pos.line()).unwrap_or(0);
        if rec.len() != 2 {
            return Err(Error::file(
                &p,
                format!("line {line}: {} fields, expected 2 (x,y)", rec.len()),
            ));
        }
        let mut v = [0.0; 2];
        for (k, col) in ["x", "y"].iter().enumerate() {
            let cell = &rec[k];
            v[k] = cell
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    Error::file(
                        &p,
                        format!("line {line}, column `{col}`: `{cell}` is not a finite number"),
                    )
                })?;
        }
        pts.push(Vector2::new(v[0], v[1]));
    }
    Ok(pts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_is_a_closed_loop_with_landmarks_near_the_path() {
        let m = Map::builtin();
        assert_eq!(m.waypoints.len(), 17);
        assert_eq!(m.landmarks.len(), 35);
        assert_eq!(*m.waypoints.last().unwrap(), Vector2::zeros());
        let mut len = m.waypoints[0].norm();
        for w in m.waypoints.windows(2) {
            len += (w[1] - w[0]).norm();
        }
        assert!((550.0..650.0).contains(&len), "loop length {len}");
        // Every landmark is within 30 m (the sensor range) of some waypoint
        // segment, so it gets observed.
        let path: Vec<Vector2<f64>> = std::iter::once(Vector2::zeros())
            .chain(m.waypoints.iter().copied())
            .collect();
        for (i, l) in m.landmarks.iter().enumerate() {
            let d = path
                .windows(2)
                .map(|s| {
                    let (a, b) = (s[0], s[1]);
                    let t = ((l - a).dot(&(b - a)) / (b - a).norm_squared()).clamp(0.0, 1.0);
                    (l - (a + (b - a) * t)).norm()
                })
                .fold(f64::INFINITY, f64::min);
            assert!(d < 20.0, "landmark {i} is {d} m from the path");
        }
    }
}
