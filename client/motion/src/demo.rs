//! Demonstrations: reading CSV recordings (`t,<axis>,…`), normalizing their duration to 1 s and
//! resampling them on a uniform grid (section II-B).
//!
//! A recording of x, y, z may carry the end frame's orientation as a unit quaternion after the
//! position: `t,x,y,z,qw,qx,qy,qz` (only in this order, only after exactly x, y, z). Each row's
//! quaternion is validated by [`quaternion_from_wxyz`] (finite, |q| within 1e-3 of 1) and the
//! samples are sign-unwrapped ([`unwrap_signs`]): q and −q are the same rotation and trackers
//! print either.

use std::path::Path;

use nalgebra::UnitQuaternion;

use crate::error::MotionError;
use crate::quaternion::{normalize_orientations, quaternion_from_wxyz, unwrap_signs};

/// Header names of the orientation columns, in the only accepted order.
pub const ORIENTATION_COLUMNS: [&str; 4] = ["qw", "qx", "qy", "qz"];

/// Fewest rows a demonstration may have (three are needed for a second derivative).
pub const MIN_ROWS: usize = 3;

/// One demonstration: sample times and one position column per axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Demo {
    /// Where it came from (file path or embedded name).
    pub source: String,
    /// Axis names from the header, e.g. `["x", "y", "z"]`.
    pub axes: Vec<String>,
    /// Sample times in seconds, strictly increasing.
    pub t_s: Vec<f64>,
    /// `positions[axis][sample]` in metres.
    pub positions: Vec<Vec<f64>>,
    /// End-frame orientation per sample (`qw,qx,qy,qz` columns; sign-unwrapped by
    /// [`Demo::parse_csv`]); `None` for a position-only recording.
    pub orientations: Option<Vec<UnitQuaternion<f64>>>,
}

/// A demonstration normalized to 1 s and resampled every `dt_s` (t_k = k·dt_s, k = 0..n).
#[derive(Debug, Clone, PartialEq)]
pub struct NormalizedDemo {
    /// Sample spacing in normalized seconds.
    pub dt_s: f64,
    /// `positions[axis][k]` in metres.
    pub positions: Vec<Vec<f64>>,
    /// Orientation at t_k, resampled by slerp and sign-unwrapped (`None` without orientation).
    pub orientations: Option<Vec<UnitQuaternion<f64>>>,
}

fn csv_err(file: &str, line: usize, column: usize, message: impl Into<String>) -> MotionError {
    MotionError::Csv {
        file: file.to_string(),
        line,
        column,
        message: message.into(),
    }
}

/// Whether the header carries orientation columns: any of `qw,qx,qy,qz` requires the header to
/// be exactly `t,x,y,z,qw,qx,qy,qz`, so a quaternion is never mistaken for a position axis.
fn orientation_header(source: &str, line: usize, names: &[String]) -> Result<bool, MotionError> {
    let Some(first) = names
        .iter()
        .position(|n| ORIENTATION_COLUMNS.contains(&n.as_str()))
    else {
        return Ok(false);
    };
    let expected = ["t", "x", "y", "z", "qw", "qx", "qy", "qz"];
    if names != expected {
        return Err(csv_err(
            source,
            line,
            first + 1,
            format!(
                "orientation columns must follow exactly x,y,z as `t,x,y,z,qw,qx,qy,qz`, found `{}`",
                names.join(",")
            ),
        ));
    }
    Ok(true)
}

/// Parses one data row into `out` (cleared first): as many finite numbers as header columns.
fn parse_row(
    source: &str,
    line_no: usize,
    line: &str,
    names: &[String],
    out: &mut Vec<f64>,
) -> Result<(), MotionError> {
    out.clear();
    let cells: Vec<&str> = line.split(',').collect();
    if cells.len() != names.len() {
        return Err(csv_err(
            source,
            line_no,
            cells.len().min(names.len()) + 1,
            format!("expected {} columns, found {}", names.len(), cells.len()),
        ));
    }
    for (j, c) in cells.iter().enumerate() {
        let v: f64 = c.trim().parse().map_err(|_| {
            csv_err(
                source,
                line_no,
                j + 1,
                format!("`{}` is not a number ({})", c.trim(), names[j]),
            )
        })?;
        if !v.is_finite() {
            return Err(csv_err(
                source,
                line_no,
                j + 1,
                format!("{} is {v}: values must be finite", names[j]),
            ));
        }
        out.push(v);
    }
    Ok(())
}

impl Demo {
    /// Parses CSV text; `source` names it in errors.
    pub fn parse_csv(source: &str, text: &str) -> Result<Demo, MotionError> {
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let (hl, header) = lines
            .next()
            .ok_or_else(|| csv_err(source, 0, 0, "empty file: expected a header `t,<axis>,...`"))?;
        let names: Vec<String> = header.split(',').map(|c| c.trim().to_string()).collect();
        if names.len() < 2 || names[0] != "t" {
            return Err(csv_err(
                source,
                hl + 1,
                1,
                format!("header must be `t,<axis>,...`, found `{}`", header.trim()),
            ));
        }
        for (j, n) in names.iter().enumerate().skip(1) {
            if n.is_empty() {
                return Err(csv_err(source, hl + 1, j + 1, "empty axis name in header"));
            }
            if names[1..j].contains(n) {
                return Err(csv_err(
                    source,
                    hl + 1,
                    j + 1,
                    format!("duplicate axis `{n}` in header"),
                ));
            }
        }
        let oriented = orientation_header(source, hl + 1, &names)?;
        let n_pos = if oriented { 3 } else { names.len() - 1 };
        let axes = names[1..=n_pos].to_vec();
        let mut t_s = Vec::new();
        let mut positions = vec![Vec::new(); n_pos];
        let mut orientations = Vec::new();
        let mut row = Vec::with_capacity(names.len());
        for (li, line) in lines {
            parse_row(source, li + 1, line, &names, &mut row)?;
            if let Some(&prev) = t_s.last()
                && row[0] <= prev
            {
                return Err(csv_err(
                    source,
                    li + 1,
                    1,
                    format!("t = {} does not increase (previous {prev})", row[0]),
                ));
            }
            t_s.push(row[0]);
            for (col, v) in positions.iter_mut().zip(&row[1..=n_pos]) {
                col.push(*v);
            }
            if oriented {
                let wxyz = [row[4], row[5], row[6], row[7]];
                let q = quaternion_from_wxyz(wxyz).map_err(|e| {
                    csv_err(source, li + 1, 5, format!("orientation qw,qx,qy,qz: {e}"))
                })?;
                orientations.push(q);
            }
        }
        if t_s.len() < MIN_ROWS {
            return Err(csv_err(
                source,
                0,
                0,
                format!("{} data rows; at least {MIN_ROWS} are needed", t_s.len()),
            ));
        }
        unwrap_signs(&mut orientations);
        Ok(Demo {
            source: source.to_string(),
            axes,
            t_s,
            positions,
            orientations: oriented.then_some(orientations),
        })
    }

    /// Reads one CSV file.
    pub fn read_csv(path: &Path) -> Result<Demo, MotionError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| MotionError::Io {
            path: name.clone(),
            message: e.to_string(),
        })?;
        Demo::parse_csv(&name, &text)
    }

    /// Writes the demonstration as CSV text (`t,<axes>`, full f64 precision).
    pub fn to_csv(&self) -> String {
        let mut s = String::from("t");
        for a in &self.axes {
            s.push(',');
            s.push_str(a);
        }
        if self.orientations.is_some() {
            s.push_str(",qw,qx,qy,qz");
        }
        s.push('\n');
        for (k, t) in self.t_s.iter().enumerate() {
            s.push_str(&format!("{t:.4}"));
            for p in &self.positions {
                s.push_str(&format!(",{:.6}", p[k]));
            }
            if let Some(q) = self.orientations.as_ref().and_then(|o| o.get(k)) {
                s.push_str(&format!(",{:.6},{:.6},{:.6},{:.6}", q.w, q.i, q.j, q.k));
            }
            s.push('\n');
        }
        s
    }

    /// Duration in seconds.
    pub fn duration_s(&self) -> f64 {
        self.t_s[self.t_s.len() - 1] - self.t_s[0]
    }

    /// The same demonstration with every sample of a 3-axis (x, y, z) recording moved by
    /// `place` and every orientation (if any) by `orient`, e.g. into another robot's workspace;
    /// `None` unless it has exactly 3 axes.
    pub fn placed(
        &self,
        place: impl Fn([f64; 3]) -> [f64; 3],
        orient: impl Fn(&UnitQuaternion<f64>) -> UnitQuaternion<f64>,
    ) -> Option<Demo> {
        let [x, y, z] = self.positions.as_slice() else {
            return None;
        };
        let mut positions: Vec<Vec<f64>> = (0..3).map(|_| Vec::with_capacity(x.len())).collect();
        for k in 0..x.len() {
            let p = place([x[k], y[k], z[k]]);
            for (axis, v) in positions.iter_mut().zip(p) {
                axis.push(v);
            }
        }
        Some(Demo {
            positions,
            orientations: self
                .orientations
                .as_ref()
                .map(|qs| qs.iter().map(&orient).collect()),
            ..self.clone()
        })
    }

    /// The demonstration with its time normalized to [0, 1] and linearly resampled every `dt_s`
    /// (1/dt_s rounded to the nearest integer of intervals).
    pub fn normalize(&self, dt_s: f64) -> Result<NormalizedDemo, MotionError> {
        if !(dt_s.is_finite() && dt_s > 0.0 && dt_s <= 0.5) {
            return Err(MotionError::InvalidParam {
                field: "dt_s",
                value: dt_s,
                allowed: "finite, in (0, 0.5]",
            });
        }
        let n = (1.0 / dt_s).round() as usize;
        let dt = 1.0 / n as f64;
        let (t0, dur) = (self.t_s[0], self.duration_s());
        let mut positions: Vec<Vec<f64>> = (0..self.positions.len())
            .map(|_| Vec::with_capacity(n + 1))
            .collect();
        let mut seg = 0;
        for k in 0..=n {
            let t = t0 + dur * (k as f64 * dt);
            while seg + 2 < self.t_s.len() && self.t_s[seg + 1] < t {
                seg += 1;
            }
            let (ta, tb) = (self.t_s[seg], self.t_s[seg + 1]);
            let w = ((t - ta) / (tb - ta)).clamp(0.0, 1.0);
            for (out, col) in positions.iter_mut().zip(&self.positions) {
                out.push(col[seg] + w * (col[seg + 1] - col[seg]));
            }
        }
        let orientations = match &self.orientations {
            Some(qs) => Some(normalize_orientations(&self.t_s, qs, dt_s)?),
            None => None,
        };
        Ok(NormalizedDemo {
            dt_s: dt,
            positions,
            orientations,
        })
    }
}

/// Reads every `*.csv` in `dir`, sorted by file name, and checks they share the same axes.
pub fn read_dir(dir: &Path) -> Result<Vec<Demo>, MotionError> {
    let name = dir.display().to_string();
    let io = |e: std::io::Error| MotionError::Io {
        path: name.clone(),
        message: e.to_string(),
    };
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .map_err(io)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == "csv"))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(MotionError::Demos(format!("no *.csv files in {name}")));
    }
    let demos = files
        .iter()
        .map(|p| Demo::read_csv(p))
        .collect::<Result<Vec<_>, _>>()?;
    check_same_axes(&demos)?;
    Ok(demos)
}

/// Errors unless every demonstration has the axes of the first (in the same order) and all or
/// none carry orientation columns.
pub fn check_same_axes(demos: &[Demo]) -> Result<(), MotionError> {
    let first = demos
        .first()
        .ok_or_else(|| MotionError::Demos("no demonstrations".into()))?;
    for d in &demos[1..] {
        if d.orientations.is_some() != first.orientations.is_some() {
            let has = |d: &Demo| {
                if d.orientations.is_some() {
                    "has orientation columns qw,qx,qy,qz"
                } else {
                    "has no orientation columns"
                }
            };
            return Err(MotionError::Csv {
                file: d.source.clone(),
                line: 1,
                column: 0,
                message: format!(
                    "{} but {} {}: all demonstrations or none must carry orientation",
                    has(d),
                    first.source,
                    has(first)
                ),
            });
        }
        if d.axes != first.axes {
            return Err(MotionError::Csv {
                file: d.source.clone(),
                line: 1,
                column: 0,
                message: format!(
                    "axes {:?} differ from {:?} in {}",
                    d.axes, first.axes, first.source
                ),
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> String {
        Demo::parse_csv("d.csv", text).unwrap_err().to_string()
    }

    #[test]
    fn parses_and_normalizes() {
        let d = Demo::parse_csv("d.csv", "t,x,y\n0,0,1\n1,1,1\n2,2,3\n4,4,3\n").unwrap();
        assert_eq!(d.axes, vec!["x", "y"]);
        let n = d.normalize(0.25).unwrap();
        assert_eq!(n.positions[0], vec![0.0, 1.0, 2.0, 3.0, 4.0]);
        assert_eq!(n.positions[1], vec![1.0, 1.0, 3.0, 3.0, 3.0]);
        let back = Demo::parse_csv("e.csv", &d.to_csv()).unwrap();
        assert_eq!(back.positions, d.positions);
    }

    #[test]
    fn errors_name_file_line_column() {
        assert_eq!(
            err("t,x\n0,1\n1,nan\n2,3\n"),
            "d.csv:3:2: x is NaN: values must be finite"
        );
        assert_eq!(
            err("t,x\n0,1\n0,2\n2,3\n"),
            "d.csv:3:1: t = 0 does not increase (previous 0)"
        );
        assert_eq!(
            err("t,x\n0,1\n1,2\n"),
            "d.csv: 2 data rows; at least 3 are needed"
        );
        assert_eq!(
            err("t,x\n0,1\n1,abc\n2,3\n"),
            "d.csv:3:2: `abc` is not a number (x)"
        );
        assert_eq!(
            err("t,x,y\n0,1,2\n1,2\n2,3,4\n"),
            "d.csv:3:3: expected 3 columns, found 2"
        );
        assert!(err("time,x\n0,1\n").contains("d.csv:1:1: header"));
        assert!(err("").contains("empty file"));
        assert!(err("t,x,x\n0,1,1\n").contains("duplicate axis"));
    }

    #[test]
    fn orientation_columns_parsed_unwrapped_and_written_back() {
        // Rotations about z by 0, 20, 40, 60 degrees; the third row printed with the other sign.
        let row = |t: f64, deg: f64, sign: f64| {
            let h = (0.5 * deg).to_radians();
            format!(
                "{t},0.1,0.2,0.3,{},{},{},{}\n",
                sign * h.cos(),
                0.0,
                0.0,
                sign * h.sin()
            )
        };
        let text = format!(
            "t,x,y,z,qw,qx,qy,qz\n{}{}{}{}",
            row(0.0, 0.0, 1.0),
            row(0.1, 20.0, 1.0),
            row(0.2, 40.0, -1.0),
            row(0.3, 60.0, 1.0)
        );
        let d = Demo::parse_csv("o.csv", &text).unwrap();
        assert_eq!(d.axes, vec!["x", "y", "z"]);
        let qs = d.orientations.as_ref().unwrap();
        assert_eq!(qs.len(), 4);
        assert!(qs[2].w > 0.0, "the flipped sample is unwrapped");
        assert!(qs.windows(2).all(|w| w[0].coords.dot(&w[1].coords) > 0.0));
        let n = d.normalize(0.5).unwrap();
        let nq = n.orientations.as_ref().unwrap();
        assert_eq!(nq.len(), 3);
        // Halfway in time is 30 degrees (slerp between the 20 and 40 degree samples).
        let deg = 2.0 * nq[1].k.atan2(nq[1].w).to_degrees();
        assert!((deg - 30.0).abs() < 1e-9, "{deg}");
        let back = Demo::parse_csv("o2.csv", &d.to_csv()).unwrap();
        for (a, b) in back.orientations.unwrap().iter().zip(qs) {
            assert!(crate::quaternion::angular_distance_rad(a, b) < 1e-5);
        }
        let placed = d.placed(|p| [p[0] + 1.0, p[1], p[2]], |q| *q).unwrap();
        assert_eq!(placed.orientations, d.orientations);
    }

    #[test]
    fn bad_orientation_rows_name_file_and_line() {
        let head = "t,x,y,z,qw,qx,qy,qz\n0,0,0,0,1,0,0,0\n";
        assert_eq!(
            err(&format!("{head}1,0,0,0,nan,0,0,0\n2,0,0,0,1,0,0,0\n")),
            "d.csv:3:5: qw is NaN: values must be finite"
        );
        let e = err(&format!("{head}1,0,0,0,1,0.2,0,0\n2,0,0,0,1,0,0,0\n"));
        assert!(
            e.starts_with("d.csv:3:5: orientation qw,qx,qy,qz:") && e.contains("norm"),
            "{e}"
        );
        let e = err(&format!("{head}1,0,0,0,1,0,0,0\n2,0,0,0,0,0,0,0\n"));
        assert!(e.starts_with("d.csv:4:5:") && e.contains("norm"), "{e}");
        // Orientation columns only after exactly x, y, z, all four in order.
        for h in [
            "t,x,y,qw,qx,qy,qz",
            "t,x,y,z,qw,qx,qy",
            "t,x,y,z,qx,qw,qy,qz",
        ] {
            let e = err(&format!("{h}\n0,0,0,0,1,0,0\n"));
            assert!(
                e.starts_with("d.csv:1:") && e.contains("t,x,y,z,qw,qx,qy,qz"),
                "{e}"
            );
        }
        // All or none of a set carry orientation.
        let a = Demo::parse_csv(
            "a.csv",
            &format!("{head}1,0,0,0,1,0,0,0\n2,0,0,0,1,0,0,0\n"),
        )
        .unwrap();
        let b = Demo::parse_csv("b.csv", "t,x,y,z\n0,0,0,0\n1,1,1,1\n2,2,2,2\n").unwrap();
        let e = check_same_axes(&[a, b]).unwrap_err().to_string();
        assert!(
            e.starts_with("b.csv:1:") && e.contains("orientation"),
            "{e}"
        );
    }

    #[test]
    fn differing_axes_rejected() {
        let a = Demo::parse_csv("a.csv", "t,x,y\n0,0,0\n1,1,1\n2,2,2\n").unwrap();
        let b = Demo::parse_csv("b.csv", "t,x,z\n0,0,0\n1,1,1\n2,2,2\n").unwrap();
        let e = check_same_axes(&[a, b]).unwrap_err().to_string();
        assert!(e.starts_with("b.csv:1:") && e.contains("a.csv"), "{e}");
    }

    #[test]
    fn reads_directory_sorted() {
        let dir = std::env::temp_dir().join(format!("lfd-motion-demo-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("b.csv"), "t,x\n0,5\n1,6\n2,7\n").unwrap();
        std::fs::write(dir.join("a.csv"), "t,x\n0,1\n1,2\n2,3\n").unwrap();
        std::fs::write(dir.join("notes.txt"), "ignored").unwrap();
        let d = read_dir(&dir).unwrap();
        assert_eq!(d.len(), 2);
        assert!(d[0].source.ends_with("a.csv"));
        std::fs::remove_dir_all(&dir).unwrap();
        assert!(read_dir(&dir).is_err());
    }
}
