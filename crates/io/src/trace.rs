//! Motion-capture marker traces: `.trc` (Motion Analysis / OpenSim) and CSV.
//!
//! * `.trc`, tab separated: line 1 `PathFileType ...`; line 2 the header keys (`DataRate`,
//!   `CameraRate`, `NumFrames`, `NumMarkers`, `Units`, ...) and line 3 their values, matched by
//!   column; line 4 `Frame#`, `Time` and the marker names (each followed by two empty cells);
//!   line 5 the `X1 Y1 Z1 ...` labels; then (after optional blank lines) one row per frame:
//!   frame number, time (s), `x y z` per marker. `Units` `mm`, `cm` or `m` (converted to mm).
//!   The number of rows must equal `NumFrames` and the number of names `NumMarkers`.
//! * CSV, comma separated, optionally double-quoted fields: a header with a time column named
//!   `time` or `t` (s, case-insensitive), `<marker>_x`, `<marker>_y`, `<marker>_z` columns (mm,
//!   in any order, markers ordered by first appearance) and optionally a `frame` column
//!   (ignored). The rate is `(frames - 1) / (t_last - t_first)` (0 for a single frame).
//!
//! A marker whose cells are empty (or `NaN`) in a frame is missing: its position is NaN in all
//! three coordinates (never zero-filled) and each contiguous missing run is reported as a
//! [`Gap`]. Times must be finite and strictly increasing.

use std::fmt::Write as _;
use std::path::Path;

use crate::diagnostics::{self, read_by_extension, show, FileError};

/// A contiguous run of frames in which a marker is missing (inclusive frame indices, 0-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Gap {
    /// Index into [`Trace::markers`].
    pub marker: usize,
    pub first_frame: usize,
    pub last_frame: usize,
}

/// Marker trajectories.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    /// Sampling rate, Hz.
    pub rate_hz: f64,
    /// Time of each frame, s.
    pub time_s: Vec<f64>,
    pub markers: Vec<String>,
    /// `positions_mm[marker][frame]`, mm; NaN where the marker is missing.
    pub positions_mm: Vec<Vec<[f64; 3]>>,
    /// Missing runs, ordered by marker then frame.
    pub gaps: Vec<Gap>,
}

/// The missing runs of `positions_mm` (`[marker][frame]`): frames with any NaN coordinate.
pub fn find_gaps(positions_mm: &[Vec<[f64; 3]>]) -> Vec<Gap> {
    let mut gaps = Vec::new();
    for (marker, track) in positions_mm.iter().enumerate() {
        let mut start = None;
        for (f, p) in track.iter().enumerate() {
            let missing = p.iter().any(|c| c.is_nan());
            match (missing, start) {
                (true, None) => start = Some(f),
                (false, Some(s)) => {
                    gaps.push(Gap {
                        marker,
                        first_frame: s,
                        last_frame: f - 1,
                    });
                    start = None;
                }
                _ => {}
            }
        }
        if let Some(s) = start {
            gaps.push(Gap {
                marker,
                first_frame: s,
                last_frame: track.len() - 1,
            });
        }
    }
    gaps
}

/// Error reading a trace: the file (when read from a path) and what went wrong.
pub type TraceError = FileError<TraceErrorKind>;

/// What went wrong reading a trace. Lines and columns are 1-based.
#[derive(Debug, thiserror::Error)]
pub enum TraceErrorKind {
    #[error("cannot read file: {0}")]
    Io(#[source] std::io::Error),
    #[error("unknown extension '{extension}' (expected .trc or .csv)")]
    UnknownExtension { extension: String },
    #[error("line {line}, column {column}: expected {expected}, found {found}")]
    Syntax {
        line: usize,
        column: usize,
        expected: String,
        found: String,
    },
    #[error("line {line}: {what}: expected {expected}, found {found}")]
    Count {
        line: usize,
        what: String,
        expected: usize,
        found: usize,
    },
    #[error("line {line}: unknown units '{units}' (expected mm, cm or m)")]
    UnknownUnits { line: usize, units: String },
}

fn syntax(
    line: usize,
    column: usize,
    expected: impl Into<String>,
    found: impl Into<String>,
) -> TraceErrorKind {
    TraceErrorKind::Syntax {
        line,
        column,
        expected: expected.into(),
        found: found.into(),
    }
}

/// Reads a `.trc` or `.csv` file, chosen by the extension (case-insensitive).
pub fn read_trace_file(path: &Path) -> Result<Trace, TraceError> {
    read_by_extension(
        path,
        &[("trc", read_trc), ("csv", read_trace_csv)],
        |extension| TraceErrorKind::UnknownExtension { extension },
        TraceErrorKind::Io,
    )
}

/// Lines of the input (1-based numbers) without `\r`; invalid UTF-8 is an error.
fn text_lines(bytes: &[u8]) -> Result<Vec<(usize, &str)>, TraceErrorKind> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let line = diagnostics::line_of(bytes, e.valid_up_to());
        syntax(line, 1, "UTF-8 text", "invalid bytes")
    })?;
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    Ok(text
        .split('\n')
        .enumerate()
        .map(|(i, l)| (i + 1, l.strip_suffix('\r').unwrap_or(l)))
        .collect())
}

/// A coordinate cell: `None` when missing (empty or NaN).
fn coord(cell: &str, line: usize, column: usize) -> Result<Option<f64>, TraceErrorKind> {
    let t = cell.trim();
    if t.is_empty() || t.eq_ignore_ascii_case("nan") {
        return Ok(None);
    }
    match t.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(Some(v)),
        _ => Err(syntax(
            line,
            column,
            "a finite coordinate or an empty cell",
            show(t),
        )),
    }
}

/// Builds one frame's marker positions from coordinate cells (`cells[3 m + c]`), scaled.
fn frame_positions(
    cells: &[&str],
    n_markers: usize,
    first_column: usize,
    scale: f64,
    line: usize,
    out: &mut [Vec<[f64; 3]>],
) -> Result<(), TraceErrorKind> {
    for (m, track) in out.iter_mut().enumerate().take(n_markers) {
        let mut p = [0.0; 3];
        let mut missing = false;
        for (c, slot) in p.iter_mut().enumerate() {
            let k = 3 * m + c;
            match coord(cells.get(k).copied().unwrap_or(""), line, first_column + k)? {
                Some(v) => *slot = v * scale,
                None => missing = true,
            }
        }
        track.push(if missing { [f64::NAN; 3] } else { p });
    }
    Ok(())
}

fn check_time(t: &str, line: usize, column: usize, times: &[f64]) -> Result<f64, TraceErrorKind> {
    let v = t
        .trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| syntax(line, column, "a finite time (s)", show(t.trim())))?;
    if let Some(&prev) = times.last() {
        if v <= prev {
            return Err(syntax(
                line,
                column,
                format!("a time after {prev} s (times strictly increasing)"),
                v.to_string(),
            ));
        }
    }
    Ok(v)
}

/// Reads a `.trc` trace (see the module docs).
pub fn read_trc(bytes: &[u8]) -> Result<Trace, TraceError> {
    Ok(parse_trc(bytes)?)
}

fn parse_trc(bytes: &[u8]) -> Result<Trace, TraceErrorKind> {
    let lines = text_lines(bytes)?;
    let get = |i: usize, expected: &str| {
        lines
            .get(i)
            .copied()
            .ok_or_else(|| syntax(lines.len(), 1, expected, "end of file"))
    };
    let (l1, first) = get(0, "'PathFileType'")?;
    if !first
        .split('\t')
        .next()
        .unwrap_or("")
        .trim()
        .eq_ignore_ascii_case("PathFileType")
    {
        return Err(syntax(l1, 1, "'PathFileType' (a .trc header)", show(first)));
    }
    let (lk, keys) = get(1, "the header keys (DataRate, NumFrames, ...)")?;
    let (lv, values) = get(2, "the header values")?;
    let keys: Vec<&str> = keys.split('\t').map(str::trim).collect();
    let values: Vec<&str> = values.split('\t').map(str::trim).collect();
    let value = |key: &str| -> Result<(usize, &str), TraceErrorKind> {
        let col = keys
            .iter()
            .position(|k| k.eq_ignore_ascii_case(key))
            .ok_or_else(|| syntax(lk, keys.len() + 1, format!("header key '{key}'"), "none"))?;
        let v = values.get(col).copied().unwrap_or("");
        if v.is_empty() {
            return Err(syntax(
                lv,
                col + 1,
                format!("a value for '{key}'"),
                "an empty cell",
            ));
        }
        Ok((col + 1, v))
    };
    let number = |key: &str| -> Result<f64, TraceErrorKind> {
        let (col, v) = value(key)?;
        v.parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| syntax(lv, col, format!("a number for '{key}'"), show(v)))
    };
    let count = |key: &str| -> Result<usize, TraceErrorKind> {
        let (col, v) = value(key)?;
        v.parse::<usize>().map_err(|_| {
            syntax(
                lv,
                col,
                format!("a non-negative integer for '{key}'"),
                show(v),
            )
        })
    };
    let rate_hz = number("DataRate")?;
    if rate_hz <= 0.0 {
        let (col, v) = value("DataRate")?;
        return Err(syntax(lv, col, "a positive DataRate", show(v)));
    }
    let n_frames = count("NumFrames")?;
    let n_markers = count("NumMarkers")?;
    let (ucol, units) = value("Units")?;
    let _ = ucol;
    let scale = match units.to_ascii_lowercase().as_str() {
        "mm" => 1.0,
        "cm" => 10.0,
        "m" => 1000.0,
        _ => {
            return Err(TraceErrorKind::UnknownUnits {
                line: lv,
                units: units.to_owned(),
            })
        }
    };

    // Marker names.
    let (ln, names_row) = get(3, "the 'Frame# Time <markers>' row")?;
    let cells: Vec<&str> = names_row.split('\t').map(str::trim).collect();
    if !cells
        .first()
        .is_some_and(|c| c.eq_ignore_ascii_case("Frame#"))
    {
        return Err(syntax(
            ln,
            1,
            "'Frame#'",
            show(cells.first().copied().unwrap_or("")),
        ));
    }
    let mut markers = Vec::new();
    for (i, c) in cells.iter().enumerate().skip(2) {
        if c.is_empty() {
            continue;
        }
        if (i - 2) % 3 != 0 {
            return Err(syntax(
                ln,
                i + 1,
                "marker names in columns 3, 6, 9, ... (each followed by two empty cells)",
                show(c),
            ));
        }
        markers.push((*c).to_owned());
    }
    if markers.len() != n_markers {
        return Err(TraceErrorKind::Count {
            line: ln,
            what: "marker names (NumMarkers)".into(),
            expected: n_markers,
            found: markers.len(),
        });
    }
    let (lx, xyz) = get(4, "the 'X1 Y1 Z1 ...' row")?;
    let labels = xyz
        .split('\t')
        .skip(2)
        .filter(|c| !c.trim().is_empty())
        .count();
    if labels != 3 * n_markers {
        return Err(TraceErrorKind::Count {
            line: lx,
            what: "coordinate labels (X1 Y1 Z1 ...)".into(),
            expected: 3 * n_markers,
            found: labels,
        });
    }

    let mut time_s = Vec::new();
    let mut positions_mm = vec![Vec::new(); n_markers];
    let mut last_line = lx;
    for &(line, row) in lines.iter().skip(5) {
        if row.trim().is_empty() {
            continue;
        }
        last_line = line;
        let cells: Vec<&str> = row.split('\t').collect();
        let frame = cells.first().copied().unwrap_or("").trim();
        if frame.parse::<f64>().is_err() {
            return Err(syntax(line, 1, "a frame number", show(frame)));
        }
        let t = cells.get(1).copied().unwrap_or("");
        time_s.push(check_time(t, line, 2, &time_s)?);
        let coords = cells.get(2..).unwrap_or(&[]);
        if let Some(k) = coords
            .iter()
            .enumerate()
            .skip(3 * n_markers)
            .find(|(_, c)| !c.trim().is_empty())
            .map(|(k, _)| k)
        {
            return Err(syntax(
                line,
                k + 3,
                format!("{} coordinate columns", 3 * n_markers),
                show(coords[k].trim()),
            ));
        }
        frame_positions(coords, n_markers, 3, scale, line, &mut positions_mm)?;
    }
    if time_s.len() != n_frames {
        return Err(TraceErrorKind::Count {
            line: last_line,
            what: "data rows (NumFrames)".into(),
            expected: n_frames,
            found: time_s.len(),
        });
    }
    let gaps = find_gaps(&positions_mm);
    Ok(Trace {
        rate_hz,
        time_s,
        markers,
        positions_mm,
        gaps,
    })
}

/// Splits a CSV line into fields, honouring double quotes (`""` inside quotes is a quote).
fn csv_fields(line: &str, line_no: usize) -> Result<Vec<String>, TraceErrorKind> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut chars = line.chars().peekable();
    let mut quoted = false;
    let mut was_quoted = false;
    while let Some(c) = chars.next() {
        if quoted {
            if c == '"' {
                if chars.peek() == Some(&'"') {
                    cur.push('"');
                    chars.next();
                } else {
                    quoted = false;
                }
            } else {
                cur.push(c);
            }
        } else if c == '"' && cur.trim().is_empty() && !was_quoted {
            cur.clear();
            quoted = true;
            was_quoted = true;
        } else if c == ',' {
            out.push(std::mem::take(&mut cur));
            was_quoted = false;
        } else {
            cur.push(c);
        }
    }
    if quoted {
        return Err(syntax(
            line_no,
            out.len() + 1,
            "a closing '\"'",
            "end of line",
        ));
    }
    out.push(cur);
    Ok(out)
}

/// Reads a CSV trace (see the module docs).
pub fn read_trace_csv(bytes: &[u8]) -> Result<Trace, TraceError> {
    Ok(parse_csv(bytes)?)
}

fn parse_csv(bytes: &[u8]) -> Result<Trace, TraceErrorKind> {
    let lines = text_lines(bytes)?;
    let mut rows = lines.iter().filter(|(_, l)| !l.trim().is_empty());
    let &(lh, header) = rows
        .next()
        .ok_or_else(|| syntax(1, 1, "a header row (time, <marker>_x, ...)", "no content"))?;
    let names = csv_fields(header, lh)?;
    let mut time_col = None;
    let mut markers: Vec<String> = Vec::new();
    // columns[marker][axis] = column index.
    let mut columns: Vec<[Option<usize>; 3]> = Vec::new();
    for (i, raw) in names.iter().enumerate() {
        let name = raw.trim();
        let lower = name.to_ascii_lowercase();
        if lower == "time" || lower == "t" {
            if time_col.is_some() {
                return Err(syntax(lh, i + 1, "a single time column", show(name)));
            }
            time_col = Some(i);
            continue;
        }
        if lower == "frame" || lower == "frame#" {
            continue;
        }
        let axis = match lower.get(lower.len().saturating_sub(2)..) {
            Some("_x") => 0,
            Some("_y") => 1,
            Some("_z") => 2,
            _ => {
                return Err(syntax(
                    lh,
                    i + 1,
                    "a column 'time', 't', 'frame' or '<marker>_x|_y|_z'",
                    show(name),
                ))
            }
        };
        let marker = &name[..name.len() - 2];
        if marker.is_empty() {
            return Err(syntax(
                lh,
                i + 1,
                "a marker name before the _x/_y/_z suffix",
                show(name),
            ));
        }
        let m = match markers.iter().position(|x| x == marker) {
            Some(m) => m,
            None => {
                markers.push(marker.to_owned());
                columns.push([None; 3]);
                markers.len() - 1
            }
        };
        if columns[m][axis].is_some() {
            return Err(syntax(
                lh,
                i + 1,
                format!("one column {name}"),
                "a duplicate",
            ));
        }
        columns[m][axis] = Some(i);
    }
    let time_col =
        time_col.ok_or_else(|| syntax(lh, 1, "a time column named 'time' or 't'", "none"))?;
    for (m, cols) in columns.iter().enumerate() {
        if let Some(axis) = cols.iter().position(|c| c.is_none()) {
            return Err(syntax(
                lh,
                names.len(),
                format!("a column {}_{}", markers[m], ["x", "y", "z"][axis]),
                "none",
            ));
        }
    }

    let mut time_s = Vec::new();
    let mut positions_mm = vec![Vec::new(); markers.len()];
    for &(line, row) in rows {
        let cells = csv_fields(row, line)?;
        if let Some(k) = cells
            .iter()
            .enumerate()
            .skip(names.len())
            .find(|(_, c)| !c.trim().is_empty())
            .map(|(k, _)| k)
        {
            return Err(syntax(
                line,
                k + 1,
                format!("{} columns as in the header", names.len()),
                show(cells[k].trim()),
            ));
        }
        let t = cells.get(time_col).map(String::as_str).unwrap_or("");
        time_s.push(check_time(t, line, time_col + 1, &time_s)?);
        for (m, cols) in columns.iter().enumerate() {
            let mut p = [0.0; 3];
            let mut missing = false;
            for (axis, slot) in p.iter_mut().enumerate() {
                let col = cols[axis].unwrap_or(0);
                let cell = cells.get(col).map(String::as_str).unwrap_or("");
                match coord(cell, line, col + 1)? {
                    Some(v) => *slot = v,
                    None => missing = true,
                }
            }
            positions_mm[m].push(if missing { [f64::NAN; 3] } else { p });
        }
    }
    let rate_hz = match (time_s.first(), time_s.last()) {
        (Some(&a), Some(&b)) if time_s.len() > 1 => (time_s.len() - 1) as f64 / (b - a),
        _ => 0.0,
    };
    let gaps = find_gaps(&positions_mm);
    Ok(Trace {
        rate_hz,
        time_s,
        markers,
        positions_mm,
        gaps,
    })
}

fn csv_quote(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) || s.trim() != s {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

/// Writes `trace` as CSV: `time,<m>_x,<m>_y,<m>_z,...`, numbers in shortest round-trip form,
/// empty cells where a marker is missing. [`read_trace_csv`] reads it back (the rate is then
/// recomputed from the times). Frames beyond a marker's track are written as missing.
pub fn write_trace_csv(trace: &Trace) -> String {
    let mut out = String::from("time");
    for m in &trace.markers {
        for axis in ["x", "y", "z"] {
            out.push(',');
            out.push_str(&csv_quote(&format!("{m}_{axis}")));
        }
    }
    out.push('\n');
    for (f, t) in trace.time_s.iter().enumerate() {
        let _ = write!(out, "{t}");
        for m in 0..trace.markers.len() {
            let p = trace
                .positions_mm
                .get(m)
                .and_then(|track| track.get(f))
                .copied()
                .unwrap_or([f64::NAN; 3]);
            if p.iter().all(|c| c.is_finite()) {
                let _ = write!(out, ",{},{},{}", p[0], p[1], p[2]);
            } else {
                out.push_str(",,,");
            }
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_are_runs() {
        let n = [f64::NAN; 3];
        let o = [0.0; 3];
        let g = find_gaps(&[vec![n, n, o, n], vec![o, o]]);
        assert_eq!(
            g,
            vec![
                Gap {
                    marker: 0,
                    first_frame: 0,
                    last_frame: 1
                },
                Gap {
                    marker: 0,
                    first_frame: 3,
                    last_frame: 3
                }
            ]
        );
    }

    #[test]
    fn csv_quotes() {
        assert_eq!(
            csv_fields("a,\"b,c\",\"d\"\"e\"", 1).unwrap(),
            vec!["a", "b,c", "d\"e"]
        );
        assert!(csv_fields("a,\"b", 3).is_err());
    }

    #[test]
    fn csv_round_trip_with_odd_names() {
        let t = Trace {
            rate_hz: 10.0,
            time_s: vec![0.0, 0.1, 0.2],
            markers: vec!["nip,ple \"L\"".into(), "s".into()],
            positions_mm: vec![
                vec![[1.0, 2.0, 3.0], [f64::NAN; 3], [1.5, -2.5, 1e-7]],
                vec![[0.1, 0.2, 0.3]; 3],
            ],
            gaps: vec![Gap {
                marker: 0,
                first_frame: 1,
                last_frame: 1,
            }],
        };
        let back = read_trace_csv(write_trace_csv(&t).as_bytes()).unwrap();
        assert_eq!(back.markers, t.markers);
        assert_eq!(back.gaps, t.gaps);
        assert_eq!(back.time_s, t.time_s);
        assert!((back.rate_hz - 10.0).abs() < 1e-9);
        assert_eq!(back.positions_mm[0][2], [1.5, -2.5, 1e-7]);
        assert!(back.positions_mm[0][1].iter().all(|c| c.is_nan()));
    }
}
