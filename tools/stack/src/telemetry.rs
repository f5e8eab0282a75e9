//! The daemon's `telemetry.csv`: a header line naming the columns (`t_s,tick,state,fault,q_0,…`)
//! and one comma-separated row per recorded tick.

use std::ops::Range;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// A parsed telemetry file: the header and every complete row, each with as many fields as
/// the header (checked when parsing). Fields are converted on access, with errors naming the
/// file, the line and the column.
#[derive(Debug, Clone)]
pub struct Telemetry {
    path: PathBuf,
    header: Vec<String>,
    text: String,
    /// Byte ranges of the rows in `text`, without the line ends.
    rows: Vec<Range<usize>>,
}

impl Telemetry {
    /// Reads and parses `path` (see [`Telemetry::parse`]).
    pub fn read(path: &Path) -> Result<Telemetry> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::TelemetryRead {
            path: path.to_path_buf(),
            source,
        })?;
        Telemetry::parse(path, text)
    }

    /// Parses `text`, the contents of `path` (named in errors).
    ///
    /// The daemon appends to the file while it runs: a last line without a newline is a row
    /// still being written and is left out. Every other line must have the header's number of
    /// fields ([`Error::TelemetryFields`]); a file without a complete header line is
    /// [`Error::TelemetryHeader`].
    pub fn parse(path: impl Into<PathBuf>, text: String) -> Result<Telemetry> {
        let path = path.into();
        let mut header = None;
        let mut rows = Vec::new();
        let mut start = 0;
        for (i, line) in text.split_inclusive('\n').enumerate() {
            let range = start..start + line.len();
            start = range.end;
            let Some(content) = line.strip_suffix('\n') else {
                break; // incomplete last line
            };
            let content = content.strip_suffix('\r').unwrap_or(content);
            let range = range.start..range.start + content.len();
            match &header {
                None => header = Some(content.split(',').map(str::to_owned).collect::<Vec<_>>()),
                Some(h) => {
                    let found = content.split(',').count();
                    if found != h.len() {
                        return Err(Error::TelemetryFields {
                            path,
                            line: i + 1,
                            found,
                            expected: h.len(),
                        });
                    }
                    rows.push(range);
                }
            }
        }
        let header = header.ok_or_else(|| Error::TelemetryHeader { path: path.clone() })?;
        Ok(Telemetry {
            path,
            header,
            text,
            rows,
        })
    }

    /// The file it was read from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The column names.
    pub fn header(&self) -> &[String] {
        &self.header
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// No rows (only the header).
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Index of the column named `name`; [`Error::TelemetryColumn`] if there is none.
    pub fn column(&self, name: &str) -> Result<usize> {
        self.header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| Error::TelemetryColumn {
                path: self.path.clone(),
                column: name.to_owned(),
            })
    }

    /// The arm's joint count: how many `q_<j>` columns the header has (`q_0`, `q_1`, …).
    pub fn joint_count(&self) -> usize {
        (0..)
            .take_while(|j| self.header.iter().any(|h| *h == format!("q_{j}")))
            .count()
    }

    /// Indices of the per-joint columns `<stem>_0` … `<stem>_<n-1>` for the
    /// [`Telemetry::joint_count`] n (stem `q`, `q_d`, `e1`, `tau`, `w_norm`).
    pub fn joint_columns(&self, stem: &str) -> Result<Vec<usize>> {
        (0..self.joint_count())
            .map(|j| self.column(&format!("{stem}_{j}")))
            .collect()
    }

    /// Row `index` (0 is the first row after the header). Panics if `index >= len()`.
    pub fn row(&self, index: usize) -> Row<'_> {
        let line = &self.text[self.rows[index].clone()];
        Row {
            table: self,
            index,
            fields: line.split(',').collect(),
        }
    }

    /// Every row, in file order.
    pub fn rows(&self) -> impl DoubleEndedIterator<Item = Row<'_>> + ExactSizeIterator {
        (0..self.rows.len()).map(|i| self.row(i))
    }

    /// The columns `lfdctl demo` and `lfdctl soak` use, converted.
    pub fn joint_trace(&self) -> Result<JointTrace> {
        let (t_i, tick_i, state_i) = (
            self.column("t_s")?,
            self.column("tick")?,
            self.column("state")?,
        );
        let (q_i, qd_i, e1_i) = (
            self.joint_columns("q")?,
            self.joint_columns("q_d")?,
            self.joint_columns("e1")?,
        );
        let n = self.len();
        let mut t = JointTrace {
            t_s: Vec::with_capacity(n),
            tick: Vec::with_capacity(n),
            tracking: Vec::with_capacity(n),
            q: Vec::with_capacity(n),
            q_d: Vec::with_capacity(n),
            e1: Vec::with_capacity(n),
        };
        for r in self.rows() {
            t.t_s.push(r.f64(t_i)?);
            t.tick.push(r.u64(tick_i)?);
            t.tracking.push(r.str(state_i) == "tracking");
            t.q.push(r.joints(&q_i)?);
            t.q_d.push(r.joints(&qd_i)?);
            t.e1.push(r.joints(&e1_i)?);
        }
        Ok(t)
    }
}

/// One telemetry row; fields by column index (from [`Telemetry::column`]).
#[derive(Debug, Clone)]
pub struct Row<'a> {
    table: &'a Telemetry,
    index: usize,
    fields: Vec<&'a str>,
}

impl<'a> Row<'a> {
    /// Its index among the rows.
    pub fn index(&self) -> usize {
        self.index
    }

    /// Its 1-based line number in the file (the header is line 1).
    pub fn line(&self) -> usize {
        self.index + 2
    }

    /// The field in column `col` as text. Panics if `col` is not a column index.
    pub fn str(&self, col: usize) -> &'a str {
        self.fields[col]
    }

    /// The field in column `col` as a number.
    pub fn f64(&self, col: usize) -> Result<f64> {
        self.parse(col, "a number")
    }

    /// The field in column `col` as an unsigned integer.
    pub fn u64(&self, col: usize) -> Result<u64> {
        self.parse(col, "an unsigned integer")
    }

    /// The per-joint numbers in columns `cols` (from [`Telemetry::joint_columns`]).
    pub fn joints(&self, cols: &[usize]) -> Result<Vec<f64>> {
        cols.iter().map(|&c| self.f64(c)).collect()
    }

    fn parse<T: std::str::FromStr>(&self, col: usize, expected: &'static str) -> Result<T> {
        let s = self.str(col);
        s.parse().map_err(|_| Error::TelemetryValue {
            path: self.table.path.clone(),
            line: self.line(),
            column: self.table.header[col].clone(),
            value: s.to_owned(),
            expected,
        })
    }
}

/// The telemetry columns `lfdctl demo` and `lfdctl soak` use, one entry per row.
#[derive(Debug, Clone, Default)]
pub struct JointTrace {
    /// `t_s`: seconds since the daemon started.
    pub t_s: Vec<f64>,
    /// `tick`.
    pub tick: Vec<u64>,
    /// `state == "tracking"`.
    pub tracking: Vec<bool>,
    /// `q_0` … `q_<n-1>`, rad.
    pub q: Vec<Vec<f64>>,
    /// `q_d_0` … `q_d_<n-1>`, rad.
    pub q_d: Vec<Vec<f64>>,
    /// `e1_0` … `e1_<n-1>` (q − q_d), rad.
    pub e1: Vec<Vec<f64>>,
}

impl JointTrace {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    /// No rows.
    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const JOINTS: usize = 7;

    fn header() -> String {
        let mut h = String::from("t_s,tick,state,fault");
        for f in ["q", "q_d", "e1"] {
            for j in 0..JOINTS {
                h.push_str(&format!(",{f}_{j}"));
            }
        }
        h
    }

    fn row(t: f64, tick: u64, state: &str, v: f64) -> String {
        let mut r = format!("{t},{tick},{state},none");
        for k in 0..3 * JOINTS {
            r.push_str(&format!(",{}", v + k as f64));
        }
        r
    }

    fn path() -> PathBuf {
        PathBuf::from("/state/p/telemetry.csv")
    }

    #[test]
    fn columns_by_name_and_the_demo_trace() {
        let text = format!(
            "{}\n{}\n{}\n",
            header(),
            row(0.001, 1, "holding", 0.0),
            row(0.002, 2, "tracking", 10.0)
        );
        let t = Telemetry::parse(path(), text).unwrap();
        assert_eq!(t.len(), 2);
        let st = t.column("state").unwrap();
        assert_eq!(t.row(1).str(st), "tracking");
        assert_eq!(t.row(1).line(), 3);
        let qd = t.joint_columns("q_d").unwrap();
        assert_eq!(t.row(0).joints(&qd).unwrap()[2], 9.0);
        let tr = t.joint_trace().unwrap();
        assert_eq!(tr.tick, vec![1, 2]);
        assert_eq!(tr.tracking, vec![false, true]);
        assert_eq!(tr.t_s, vec![0.001, 0.002]);
        assert_eq!(tr.q[1][0], 10.0);
        assert_eq!(tr.q_d[1][6], 23.0);
        assert_eq!(tr.e1[0][6], 20.0);
        assert_eq!(t.rows().rposition(|r| r.str(st) == "holding"), Some(0));
    }

    #[test]
    fn an_unterminated_last_line_is_a_row_being_written() {
        let text = format!(
            "{}\n{}\n0.002,2,trac",
            header(),
            row(0.001, 1, "holding", 0.0)
        );
        let t = Telemetry::parse(path(), text).unwrap();
        assert_eq!(t.len(), 1);
        let e = Telemetry::parse(path(), "t_s,tick".to_owned()).unwrap_err();
        assert!(matches!(e, Error::TelemetryHeader { .. }), "{e:?}");
        assert!(e.to_string().contains("/state/p/telemetry.csv"), "{e}");
    }

    #[test]
    fn a_short_row_is_named_by_file_and_line() {
        let text = format!(
            "{}\n{}\n0.002,2,holding\n{}\n",
            header(),
            row(0.001, 1, "holding", 0.0),
            row(0.003, 3, "holding", 0.0)
        );
        let e = Telemetry::parse(path(), text).unwrap_err();
        assert!(
            matches!(
                e,
                Error::TelemetryFields {
                    line: 3,
                    found: 3,
                    expected: 25,
                    ..
                }
            ),
            "{e:?}"
        );
        let msg = e.to_string();
        assert!(
            msg.contains("/state/p/telemetry.csv") && msg.contains("line 3"),
            "{msg}"
        );
    }

    #[test]
    fn a_bad_value_is_named_by_file_line_and_field() {
        let bad = row(0.002, 2, "tracking", 0.0).replacen(",2,", ",2.5,", 1);
        let text = format!("{}\n{}\n{bad}\n", header(), row(0.001, 1, "holding", 0.0));
        let t = Telemetry::parse(path(), text).unwrap();
        let e = t.joint_trace().unwrap_err();
        assert!(
            matches!(&e, Error::TelemetryValue { line: 3, column, value, .. } if column == "tick" && value == "2.5"),
            "{e:?}"
        );
        let msg = e.to_string();
        assert!(
            msg.contains("/state/p/telemetry.csv")
                && msg.contains("line 3")
                && msg.contains("tick"),
            "{msg}"
        );
        let nan_text = format!("{}\n{}\n", header(), row(0.001, 1, "holding", 0.0))
            .replacen(",none,0,", ",none,x,", 1);
        let t = Telemetry::parse(path(), nan_text).unwrap();
        let e = t.row(0).f64(t.column("q_0").unwrap()).unwrap_err();
        assert!(
            e.to_string().contains("field q_0: \"x\" is not a number"),
            "{e}"
        );
    }

    #[test]
    fn a_missing_column_and_a_missing_file_are_named() {
        let t = Telemetry::parse(path(), "t_s,tick\n1,2\n".to_owned()).unwrap();
        let e = t.joint_trace().unwrap_err();
        assert!(
            matches!(&e, Error::TelemetryColumn { column, .. } if column == "state"),
            "{e:?}"
        );
        assert!(e.to_string().contains("/state/p/telemetry.csv"), "{e}");
        let missing = Path::new("/nonexistent/lfd/telemetry.csv");
        let e = Telemetry::read(missing).unwrap_err();
        assert!(matches!(e, Error::TelemetryRead { .. }), "{e:?}");
        assert!(
            e.to_string().contains("/nonexistent/lfd/telemetry.csv"),
            "{e}"
        );
    }
}
