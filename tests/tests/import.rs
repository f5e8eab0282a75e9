//! `lfdctl demos import` on MCAP files written by an independent writer (PyPI's `mcap`,
//! `mcap-ros2-support`, `mcap-protobuf-support` and `foxglove-schemas-protobuf`,
//! tests/python/write_pose_mcap.py): the imported CSVs equal the poses
//! written, `lfdctl learn` learns from them, and bad files get clear errors.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use lfd_e2e::{PYTHON_MCAP, bin};

fn scratch(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lfd-e2e-import-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// Runs the independent writer; returns the poses it wrote in frame `base`, per demonstration
/// rows of `t,x,y,z,qw,qx,qy,qz`.
fn write_mcap(path: &Path, mode: &str) -> Vec<Vec<[f64; 8]>> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("python/write_pose_mcap.py");
    let json = path.with_extension("json");
    let out = Command::new("python3")
        .arg(&script)
        .arg(path)
        .arg(mode)
        .arg(&json)
        .output()
        .expect("running python3");
    assert!(out.status.success(), "{}", text(&out));
    serde_json::from_slice(&std::fs::read(&json).expect("poses JSON")).expect("poses JSON")
}

fn lfdctl(args: &[&str]) -> Output {
    Command::new(bin("lfdctl"))
        .args(args)
        .output()
        .expect("running lfdctl")
}

fn text(out: &Output) -> String {
    format!(
        "status {}\nstdout:\n{}\nstderr:\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// Runs a failing import and returns its error message (exit status 1, no panic).
fn import_error(args: &[&str]) -> String {
    let out = lfdctl(args);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!stderr.contains("panicked"), "{stderr}");
    stderr
}

/// `lfdctl demos import FILE --topic TOPIC --out OUT` and `extra` flags.
fn import_args<'a>(
    file: &'a Path,
    topic: &'a str,
    out: &'a Path,
    extra: &[&'a str],
) -> Vec<&'a str> {
    let mut args = vec![
        "demos",
        "import",
        s(file),
        "--topic",
        topic,
        "--out",
        s(out),
    ];
    args.extend_from_slice(extra);
    args
}

fn s(p: &Path) -> &str {
    p.to_str().expect("UTF-8 temp path")
}

/// The CSVs in `dir` (demo_1.csv …) against the poses written: same times from 0, positions
/// to the CSV's 1 µm, the same rotations to its 6 decimals (q and -q are one rotation).
fn check_against_written(dir: &Path, written: &[Vec<[f64; 8]>]) {
    for (n, rows) in written.iter().enumerate() {
        let path = dir.join(format!("demo_{}.csv", n + 1));
        let text = std::fs::read_to_string(&path).expect("imported CSV");
        let mut lines = text.lines();
        assert_eq!(
            lines.next(),
            Some("t,x,y,z,qw,qx,qy,qz"),
            "{}",
            path.display()
        );
        let got: Vec<Vec<f64>> = lines
            .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
            .collect();
        assert_eq!(got.len(), rows.len(), "{}", path.display());
        let mut previous_q: Option<[f64; 4]> = None;
        for (k, (g, w)) in got.iter().zip(rows).enumerate() {
            assert!(
                (g[0] - w[0]).abs() <= 5e-5,
                "{}:{k}: t {g:?} vs {w:?}",
                path.display()
            );
            for a in 1..4 {
                assert!(
                    (g[a] - w[a]).abs() <= 1e-6,
                    "{}:{k}: {g:?} vs {w:?}",
                    path.display()
                );
            }
            let dot: f64 = (4..8).map(|a| g[a] * w[a]).sum();
            assert!(
                dot.abs() >= 1.0 - 1e-6,
                "{}:{k}: {g:?} vs {w:?}",
                path.display()
            );
            // Sign-unwrapped: consecutive samples in the same hemisphere although the writer
            // flipped the sign halfway through the second demonstration.
            let q = [g[4], g[5], g[6], g[7]];
            if let Some(p) = previous_q {
                let d: f64 = (0..4).map(|a| p[a] * q[a]).sum();
                assert!(d > 0.0, "{}:{k}: sign flip left in", path.display());
            }
            previous_q = Some(q);
        }
    }
    assert!(
        !dir.join(format!("demo_{}.csv", written.len() + 1)).exists(),
        "more demonstrations than written"
    );
}

/// Imports /tracker/pose in frame `base` into `demos` and checks it against the poses written.
fn import_base_frame(mcap: &Path, demos: &Path, written: &[Vec<[f64; 8]>]) {
    let out = lfdctl(&import_args(
        mcap,
        "/tracker/pose",
        demos,
        &["--frame", "base"],
    ));
    assert!(out.status.success(), "{}", text(&out));
    check_against_written(demos, written);
}

#[test]
fn ros2_pose_stamped_imports_to_demonstrations_learn_accepts() {
    PYTHON_MCAP.require();
    let dir = scratch("ros2");
    let mcap = dir.join("poses.mcap");
    let written = write_mcap(&mcap, "ros2");
    assert_eq!(written.len(), 3, "the writer's three demonstrations");

    let out = lfdctl(&["demos", "import", s(&mcap), "--list"]);
    assert!(out.status.success(), "{}", text(&out));
    let list = String::from_utf8_lossy(&out.stdout);
    let frames = 2; // base and camera, one message each per sample
    let per_topic: usize = written.iter().map(Vec::len).sum::<usize>() * frames;
    assert!(
        list.contains(&format!(
            "/tracker/pose\tgeometry_msgs/msg/PoseStamped\tros2msg\tcdr\t{per_topic}"
        )),
        "{list}"
    );
    assert!(list.contains("/diagnostics_pose\t"), "{list}");

    let demos = dir.join("demos");
    import_base_frame(&mcap, &demos, &written);

    // lfdctl learn accepts them, and the FGMM(2) reproduces them about as well as it does the
    // shipped set (measured: MSE x 6.9e-5, y 1.1e-4, z 2.1e-4 m², orientation 0.016 rad RMS).
    let out = lfdctl(&["learn", "--demos", s(&demos), "--json"]);
    assert!(out.status.success(), "{}", text(&out));
    let learned: serde_json::Value = serde_json::from_slice(&out.stdout).expect("learn JSON");
    for axis in ["x", "y", "z"] {
        let mse = learned["mse"][axis].as_f64().expect("mse");
        assert!(mse <= 1e-3, "MSE {axis} {mse} m²: {learned}");
    }
    let rms = learned["orientation_rms_rad"]
        .as_f64()
        .expect("orientation learned");
    assert!(rms <= 0.05, "orientation RMS {rms} rad: {learned}");

    // --per-file: one demonstration spanning the pauses.
    let whole = dir.join("whole");
    let out = lfdctl(&import_args(
        &mcap,
        "/tracker/pose",
        &whole,
        &["--frame", "base", "--per-file"],
    ));
    assert!(out.status.success(), "{}", text(&out));
    assert!(whole.join("demo_1.csv").exists() && !whole.join("demo_2.csv").exists());

    // Errors name what is wrong.
    let e = import_error(&import_args(&mcap, "/nope", &dir, &[]));
    assert!(
        e.contains("no topic `/nope`") && e.contains("/tracker/pose, /diagnostics_pose"),
        "{e}"
    );
    let e = import_error(&import_args(&mcap, "/tracker/pose", &dir.join("x"), &[]));
    assert!(
        e.contains("does not increase") && e.contains("--frame"),
        "{e}"
    );
    let e = import_error(&import_args(
        &mcap,
        "/tracker/pose",
        &demos,
        &["--frame", "base"],
    ));
    assert!(
        e.contains("already holds") && e.contains("demo_1.csv"),
        "{e}"
    );
    let e = import_error(&import_args(
        &mcap,
        "/tracker/pose",
        &dir.join("y"),
        &["--frame", "base", "--split-gap-s", "0.005"],
    ));
    assert!(
        e.contains("demonstration 1") && e.contains("1 samples"),
        "{e}"
    );
    let e = import_error(&import_args(
        &mcap,
        "/tracker/pose",
        &dir.join("z"),
        &["--frame", "map"],
    ));
    assert!(
        e.contains("no message in frame `map`") && e.contains("base, camera"),
        "{e}"
    );

    // The file cut in the middle, as a recorder killed mid-write leaves it.
    let bytes = std::fs::read(&mcap).expect("mcap");
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).expect("cut file");
    for args in [
        vec!["demos", "import", s(&cut), "--list"],
        import_args(&cut, "/tracker/pose", &dir, &[]),
    ] {
        let e = import_error(&args);
        assert!(e.contains("cut.mcap") && e.contains("truncated"), "{e}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn foxglove_json_and_protobuf_import_and_unreadable_encodings_are_named() {
    PYTHON_MCAP.require();
    let dir = scratch("foxglove");
    for mode in ["foxglove-json", "foxglove-protobuf"] {
        let mcap = dir.join(format!("{mode}.mcap"));
        let written = write_mcap(&mcap, mode);
        import_base_frame(&mcap, &dir.join(mode), &written);
    }

    let ros1 = dir.join("ros1.mcap");
    write_mcap(&ros1, "ros1");
    let e = import_error(&import_args(&ros1, "/tracker/pose", &dir.join("p"), &[]));
    assert!(
        e.contains("ros1.mcap")
            && e.contains("`geometry_msgs/PoseStamped` (encoding `ros1msg`) with `ros1` messages")
            && e.contains("supported: geometry_msgs/msg/PoseStamped"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// zstd is what `ros2 bag record` and the MCAP writers produce unless told otherwise, lz4 the
/// other compression MCAP defines; both import exactly like uncompressed chunks, across chunk
/// boundaries (the writer's chunks are 16 KiB), and a compression outside MCAP's is named.
#[test]
fn zstd_and_lz4_chunks_import_and_an_unknown_compression_is_named() {
    PYTHON_MCAP.require();
    let dir = scratch("compressed");
    for (mode, compression) in [("ros2-zstd", "zstd"), ("ros2-lz4", "lz4")] {
        let mcap = dir.join(format!("{mode}.mcap"));
        let written = write_mcap(&mcap, mode);
        let out = lfdctl(&["demos", "import", s(&mcap), "--list"]);
        assert!(out.status.success(), "{}", text(&out));
        assert!(
            String::from_utf8_lossy(&out.stdout).contains("/tracker/pose\t"),
            "{mode}: {}",
            text(&out)
        );
        let bytes = std::fs::read(&mcap).expect("mcap");
        let tag = [
            &(compression.len() as u32).to_le_bytes()[..],
            compression.as_bytes(),
        ]
        .concat();
        let chunks = bytes.windows(tag.len()).filter(|w| *w == &tag[..]).count();
        assert!(
            chunks >= 2,
            "{mode}: {chunks} chunk records name `{compression}`"
        );
        import_base_frame(&mcap, &dir.join(mode), &written);
    }

    // The same file with its chunks claiming `lzma` (same length, so every record still parses).
    let zstd = std::fs::read(dir.join("ros2-zstd.mcap")).expect("mcap");
    let (from, to) = (b"\x04\x00\x00\x00zstd", b"\x04\x00\x00\x00lzma");
    let mut patched = zstd.clone();
    let mut at = 0;
    while let Some(i) = patched[at..].windows(from.len()).position(|w| w == from) {
        patched[at + i..at + i + to.len()].copy_from_slice(to);
        at += i + to.len();
    }
    assert_ne!(
        patched, zstd,
        "the chunk records carry the compression's name"
    );
    let lzma = dir.join("lzma.mcap");
    std::fs::write(&lzma, &patched).expect("patched file");
    let e = import_error(&import_args(&lzma, "/tracker/pose", &dir.join("q"), &[]));
    assert!(
        e.contains("lzma.mcap") && e.contains("compressed with `lzma`") && e.contains("`zstd`"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
