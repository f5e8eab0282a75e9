//! Demonstrations: reading CSV recordings (`t,<axis>,…`), normalizing their duration to 1 s and
//! resampling them on a uniform grid (section II-B).

use std::path::Path;

use crate::error::MotionError;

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
}

/// A demonstration normalized to 1 s and resampled every `dt_s` (t_k = k·dt_s, k = 0..n).
#[derive(Debug, Clone, PartialEq)]
pub struct NormalizedDemo {
    /// Sample spacing in normalized seconds.
    pub dt_s: f64,
    /// `positions[axis][k]` in metres.
    pub positions: Vec<Vec<f64>>,
}

fn csv_err(file: &str, line: usize, column: usize, message: impl Into<String>) -> MotionError {
    MotionError::Csv {
        file: file.to_string(),
        line,
        column,
        message: message.into(),
    }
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
        let axes = names[1..].to_vec();
        let mut t_s = Vec::new();
        let mut positions = vec![Vec::new(); axes.len()];
        for (li, line) in lines {
            let cells: Vec<&str> = line.split(',').collect();
            if cells.len() != names.len() {
                return Err(csv_err(
                    source,
                    li + 1,
                    cells.len().min(names.len()) + 1,
                    format!("expected {} columns, found {}", names.len(), cells.len()),
                ));
            }
            for (j, c) in cells.iter().enumerate() {
                let v: f64 = c.trim().parse().map_err(|_| {
                    csv_err(
                        source,
                        li + 1,
                        j + 1,
                        format!("`{}` is not a number ({})", c.trim(), names[j]),
                    )
                })?;
                if !v.is_finite() {
                    return Err(csv_err(
                        source,
                        li + 1,
                        j + 1,
                        format!("{} is {v}: values must be finite", names[j]),
                    ));
                }
                if j == 0 {
                    if let Some(&prev) = t_s.last()
                        && v <= prev
                    {
                        return Err(csv_err(
                            source,
                            li + 1,
                            1,
                            format!("t = {v} does not increase (previous {prev})"),
                        ));
                    }
                    t_s.push(v);
                } else {
                    positions[j - 1].push(v);
                }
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
        Ok(Demo {
            source: source.to_string(),
            axes,
            t_s,
            positions,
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
        s.push('\n');
        for (k, t) in self.t_s.iter().enumerate() {
            s.push_str(&format!("{t:.4}"));
            for p in &self.positions {
                s.push_str(&format!(",{:.6}", p[k]));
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
    /// `place`, e.g. into another robot's workspace; `None` unless it has exactly 3 axes.
    pub fn placed(&self, place: impl Fn([f64; 3]) -> [f64; 3]) -> Option<Demo> {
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
        Ok(NormalizedDemo {
            dt_s: dt,
            positions,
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

/// Errors unless every demonstration has the axes of the first (in the same order).
pub fn check_same_axes(demos: &[Demo]) -> Result<(), MotionError> {
    let first = demos
        .first()
        .ok_or_else(|| MotionError::Demos("no demonstrations".into()))?;
    for d in &demos[1..] {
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
