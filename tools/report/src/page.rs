//! `index.html` of a report folder (`lfdctl demo`, `lfdctl soak`): the summary figures with
//! their units, every SVG plot of the folder embedded as a data URI (readable offline, no
//! external resource), the latency percentiles of its `.hgrm` files as a table, and links to
//! the recording, telemetry, data files and logs that are there.
//!
//! A script in the page sets `data-images-loaded` and `data-images-total` on `<body>` once the
//! page has loaded (images decoded with a non-zero width), for a browser test to read.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use base64::Engine as _;

use crate::error::Error;
use crate::{escape, hgrm, summary_rows};

/// The percentiles of the latency table (as fractions), with their column names.
const PERCENTILES: [(f64, &str); 5] = [
    (0.5, "p50"),
    (0.9, "p90"),
    (0.99, "p99"),
    (0.999, "p99.9"),
    (0.9999, "p99.99"),
];

/// The file name of the page.
pub const INDEX_FILE_NAME: &str = "index.html";

const HEAD: &str = "<style>body{font-family:sans-serif;margin:1.5em;max-width:1400px}\
table{border-collapse:collapse;margin-bottom:1em}\
td,th{border:1px solid #ccc;padding:2px 8px;text-align:left}\
td.n{text-align:right;font-variant-numeric:tabular-nums}\
figure{margin:0 0 1.5em 0}img{max-width:100%;border:1px solid #ddd}</style>\n";

/// Counts the images after the load event, when every one has loaded or failed.
const SCRIPT: &str = "<script>window.addEventListener('load',function(){var i=document.images,n=0;\
for(var k=0;k<i.length;k++){if(i[k].complete&&i[k].naturalWidth>0)n++;}\
document.body.setAttribute('data-images-total',String(i.length));\
document.body.setAttribute('data-images-loaded',String(n));});</script>\n</body>\n</html>\n";

/// Regular files in `dir` whose name ends with `ext` (`.svg`, `.hgrm`, …), sorted by name.
fn files_with(dir: &Path, ext: &str) -> Result<Vec<PathBuf>, Error> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(Error::io("reading", dir))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && file_name(p).ends_with(ext))
        .collect();
    files.sort();
    Ok(files)
}

fn file_name(p: &Path) -> String {
    p.file_name()
        .map_or(String::new(), |n| n.to_string_lossy().into_owned())
}

/// A list of links to the files of `dir` with these exact names or suffixes that exist.
fn links(out: &mut String, dir: &Path, heading: &str, patterns: &[&str]) -> Result<(), Error> {
    let mut found: Vec<PathBuf> = Vec::new();
    for pattern in patterns {
        for f in files_with(dir, pattern)? {
            if !found.contains(&f) && (pattern.starts_with('.') || file_name(&f) == *pattern) {
                found.push(f);
            }
        }
    }
    if found.is_empty() {
        return Ok(());
    }
    let _ = writeln!(out, "<h2>{}</h2>\n<ul>", escape(heading));
    for f in &found {
        let name = escape(&file_name(f)).into_owned();
        let size = std::fs::metadata(f).map_or(0, |m| m.len());
        let _ = writeln!(
            out,
            "<li><a href=\"{name}\">{name}</a> ({:.1} kB)</li>",
            size as f64 / 1e3
        );
    }
    out.push_str("</ul>\n");
    Ok(())
}

/// The summary as a table of key and value with its unit.
fn summary_table(out: &mut String, summary: &serde_json::Value) {
    out.push_str("<h2>Summary</h2>\n<table>\n");
    let mut rows = Vec::new();
    summary_rows("", summary, &mut rows);
    for (k, v) in rows {
        let _ = writeln!(
            out,
            "<tr><th>{}</th><td>{}</td></tr>",
            escape(&k),
            escape(&v)
        );
    }
    out.push_str("</table>\n");
}

/// The percentiles of every `.hgrm` file of `dir`, in µs.
fn latency_table(out: &mut String, dir: &Path) -> Result<(), Error> {
    let hgrms = files_with(dir, ".hgrm")?;
    if hgrms.is_empty() {
        return Ok(());
    }
    out.push_str("<h2>Latency percentiles (µs)</h2>\n<table>\n<tr><th>histogram</th>");
    for (_, name) in PERCENTILES {
        let _ = write!(out, "<th>{name}</th>");
    }
    out.push_str("<th>max</th><th>samples</th></tr>\n");
    let fractions = PERCENTILES.map(|(p, _)| p);
    for h in &hgrms {
        let (values_ms, max_ms, count) = hgrm::percentiles(h, &fractions)?;
        let name = file_name(h);
        let _ = write!(
            out,
            "<tr><th>{}</th>",
            escape(name.trim_end_matches(".hgrm"))
        );
        for v in values_ms.iter().chain([&max_ms]) {
            let _ = write!(out, "<td class=\"n\">{:.1}</td>", v * 1000.0);
        }
        let _ = writeln!(out, "<td class=\"n\">{count}</td></tr>");
    }
    out.push_str("</table>\n");
    Ok(())
}

/// An SVG image as a `data:` URI (standard base64, padded: RFC 4648 section 4).
fn svg_data_uri(bytes: &[u8]) -> String {
    let encoded = base64::engine::general_purpose::STANDARD.encode(bytes);
    format!("data:image/svg+xml;base64,{encoded}")
}

/// Every SVG plot of `dir`, embedded as a base64 data URI.
fn plots(out: &mut String, dir: &Path) -> Result<(), Error> {
    let svgs = files_with(dir, ".svg")?;
    if !svgs.is_empty() {
        out.push_str("<h2>Plots</h2>\n");
    }
    for svg in &svgs {
        let bytes = std::fs::read(svg).map_err(Error::io("reading", svg))?;
        let name = escape(&file_name(svg)).into_owned();
        let _ = writeln!(
            out,
            "<figure><figcaption>{name}</figcaption><img alt=\"{name}\" src=\"{}\"></figure>",
            svg_data_uri(&bytes)
        );
    }
    Ok(())
}

/// Writes `dir/index.html` for the report in `dir` with `summary` (the summary.json value);
/// returns its path.
pub fn write_index(dir: &Path, title: &str, summary: &serde_json::Value) -> Result<PathBuf, Error> {
    let t = escape(title);
    let mut out = format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{t}</title>\n\
         {HEAD}</head>\n<body>\n<h1>{t}</h1>\n"
    );
    summary_table(&mut out, summary);
    latency_table(&mut out, dir)?;
    plots(&mut out, dir)?;
    links(
        &mut out,
        dir,
        "Recording",
        &["demo.mcap", "demo.layout.json"],
    )?;
    let data = [
        "telemetry.csv",
        "summary.json",
        "cycles.json",
        "model.toml",
        "lfd.toml",
        ".lfdlog",
        ".hgrm",
    ];
    links(&mut out, dir, "Telemetry and data", &data)?;
    links(&mut out, dir, "Logs", &[".log"])?;
    out.push_str(SCRIPT);
    let path = dir.join(INDEX_FILE_NAME);
    std::fs::write(&path, out).map_err(Error::io("writing", &path))?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn data_uris_are_rfc_4648_base64() {
        for (plain, encoded) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            let uri = svg_data_uri(plain.as_bytes());
            assert_eq!(
                uri,
                format!("data:image/svg+xml;base64,{encoded}"),
                "{plain}"
            );
        }
    }

    #[test]
    fn page_embeds_plots_escapes_text_and_links_only_existing_files() {
        let dir = std::env::temp_dir().join(format!("lfd-report-html-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let mut fig = crate::svg::Figure::new("a <plot>", 1);
        let mut p = crate::svg::Panel::new("p", "x", "y");
        p.line("l", vec![(0.0, 0.0), (1.0, 1.0)], 0);
        fig.panels.push(p);
        fig.save(&dir.join("a.svg")).unwrap();
        std::fs::write(
            dir.join("wake_error_ns.hgrm"),
            "       Value     Percentile TotalCount 1/(1-Percentile)\n\n\
             0.010 0.000000000000 1 1.00\n0.020 0.500000000000 50 2.00\n\
             0.030 0.990000000000 99 100.00\n0.050 1.000000000000 100\n",
        )
        .unwrap();
        std::fs::write(dir.join("lfdd.log"), "x").unwrap();
        let summary = serde_json::json!({
            "robot": "<b>&",
            "replay": {"mismatches": 0},
            "final_error_m": 0.000_25,
            "wake_error_p99_ns": 41_000,
        });
        let path = write_index(&dir, "demo \"x\"", &summary).unwrap();
        let html = std::fs::read_to_string(&path).unwrap();
        assert!(html.contains("<title>demo &quot;x&quot;</title>"), "{html}");
        assert!(html.contains("<tr><th>robot</th><td>&lt;b&gt;&amp;</td></tr>"));
        assert!(html.contains("<tr><th>replay.mismatches</th><td>0</td></tr>"));
        assert!(
            html.contains("<tr><th>final_error_m</th><td>250.0 µm</td></tr>"),
            "{html}"
        );
        assert!(html.contains("<tr><th>wake_error_p99_ns</th><td>41.00 µs</td></tr>"));
        let svg = std::fs::read(dir.join("a.svg")).unwrap();
        assert!(html.contains(&format!("src=\"{}\"", svg_data_uri(&svg))));
        // p50 20 µs, p90 and p99 30 µs, p99.9 and p99.99 50 µs (the last row), max 50, 100 samples.
        assert!(
            html.contains(
                "<tr><th>wake_error_ns</th><td class=\"n\">20.0</td><td class=\"n\">30.0</td>\
             <td class=\"n\">30.0</td><td class=\"n\">50.0</td><td class=\"n\">50.0</td>\
             <td class=\"n\">50.0</td><td class=\"n\">100</td></tr>"
            ),
            "{html}"
        );
        assert!(html.contains("<a href=\"lfdd.log\">"));
        assert!(
            !html.contains("demo.mcap"),
            "no recording linked when there is none"
        );
        std::fs::write(dir.join("demo.mcap"), "m").unwrap();
        write_index(&dir, "t", &summary).unwrap();
        let html = std::fs::read_to_string(&path).unwrap();
        assert!(html.contains("<a href=\"demo.mcap\">demo.mcap</a>"));
        assert!(!html.contains("src=\"http") && !html.contains("href=\"http"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
