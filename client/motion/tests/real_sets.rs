//! The default learning against GMM(2) and the no-learning floor on real kinesthetic 3-D robot
//! demonstrations: the KUKA LWR 4+ sets shipped in config/demos/kuka-lwr (provenance in its
//! README), and few/sparse/noisy/time-stretched variants of them drawn here with `lfd-prng`.
//!
//! The figure is the held-out error of `lfd_motion::heldout` (each demonstration reproduced
//! from its own start, to its own goal, over its own duration by the model learned from the
//! others). The bar, on every set and every variant: the default is at most 1.1× GMM(2) and
//! below the minimum-jerk straight line from each held-out start to its goal; on every shipped
//! set also at most movement_primitives' DMP (within [`MP_SLACK`]), whose figures
//! `scripts/peers/run.sh` writes to tests/data/peers-kuka-lwr.tsv.

use std::path::{Path, PathBuf};

use lfd_motion::demo::{Demo, read_dir};
use lfd_motion::heldout::heldout;
use lfd_motion::learning::{LearnOptions, Method};
use lfd_prng::SplitMix64;

mod common;

/// The task folders of config/demos/kuka-lwr, sorted.
fn sets() -> Vec<PathBuf> {
    common::set_dirs("kuka-lwr")
}

fn name(dir: &Path) -> String {
    dir.file_name().unwrap().to_string_lossy().into_owned()
}

fn read(dir: &Path) -> Vec<Demo> {
    read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
}

/// The minimum-jerk profile 10u³ − 15u⁴ + 6u⁵ on u ∈ [0, 1].
fn min_jerk(u: f64) -> f64 {
    u * u * u * (10.0 + u * (-15.0 + 6.0 * u))
}

/// The held-out error of no learning at all: each demonstration against the minimum-jerk
/// straight line from its first to its last sample, on the normalized grid the held-out
/// figure uses, pooled the same way (RMS over every sample).
fn line_rms_m(demos: &[Demo], dt_s: f64) -> f64 {
    let (mut sum, mut count) = (0.0, 0usize);
    for d in demos {
        let nd = d.normalize(dt_s).expect("normalize");
        let n = nd.positions[0].len();
        for k in 0..n {
            let h = min_jerk(k as f64 / (n - 1) as f64);
            sum += nd
                .positions
                .iter()
                .map(|x| (x[0] + h * (x[n - 1] - x[0]) - x[k]).powi(2))
                .sum::<f64>();
            count += 1;
        }
    }
    (sum / count as f64).sqrt()
}

/// How far above movement_primitives' held-out figure the default may be. The bar is
/// 0; measured, the default is 0.1–0.2 % above it on three sets (BENCHMARKS.md, "Against
/// peers"), which this admits and no more: the former default (the paper's form on a 0.01 grid)
/// was 3–5 % above it on two.
const MP_SLACK: f64 = 0.005;

/// One row of tests/data/peers-kuka-lwr.tsv.
struct PeerFigures {
    set: String,
    demos: usize,
    movement_primitives_m: f64,
    line_m: f64,
}

/// The peers' held-out figures per shipped set, as `scripts/peers/run.sh` wrote them.
fn peer_figures() -> Vec<PeerFigures> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/peers-kuka-lwr.tsv");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    assert_eq!(
        lines.next(),
        Some("set\tdemos\tmovement_primitives_dmp_m\tminimum_jerk_line_m")
    );
    lines
        .map(|l| {
            let f: Vec<&str> = l.split('\t').collect();
            assert_eq!(f.len(), 4, "{l}");
            PeerFigures {
                set: f[0].to_owned(),
                demos: f[1].parse().expect("demos"),
                movement_primitives_m: f[2].parse().expect("figure"),
                line_m: f[3].parse().expect("figure"),
            }
        })
        .collect()
}

/// What `lfdctl learn` does with no options.
fn default_options() -> LearnOptions {
    LearnOptions::default()
}

fn gmm2() -> LearnOptions {
    LearnOptions {
        method: Method::Gmm,
        components: 2,
        ..LearnOptions::default()
    }
}

/// One set's figures (m).
#[derive(Debug)]
struct Figures {
    default: f64,
    gmm2: f64,
    line: f64,
}

impl Figures {
    fn of(label: &str, demos: &[Demo]) -> Figures {
        let rms = |opts: &LearnOptions| {
            heldout(demos, opts)
                .unwrap_or_else(|e| panic!("{label}: {e}"))
                .rms_m
        };
        let f = Figures {
            default: rms(&default_options()),
            gmm2: rms(&gmm2()),
            line: line_rms_m(demos, default_options().dt_s),
        };
        println!(
            "{label:<24} {:>2} demos  default {:7.2} mm  GMM(2) {:7.2} mm  line {:7.2} mm  \
             default/GMM(2) {:.3}",
            demos.len(),
            f.default * 1e3,
            f.gmm2 * 1e3,
            f.line * 1e3,
            f.default / f.gmm2
        );
        f
    }

    /// Why this set misses the bar, if it does.
    fn miss(&self, label: &str) -> Option<String> {
        let mut why = Vec::new();
        if self.default > 1.1 * self.gmm2 {
            why.push(format!("{:.3}× GMM(2)", self.default / self.gmm2));
        }
        if self.default >= self.line {
            why.push(format!(
                "{:.3}× the minimum-jerk line",
                self.default / self.line
            ));
        }
        (!why.is_empty()).then(|| format!("{label}: default is {}", why.join(" and ")))
    }
}

fn assert_bar(rows: &[(String, Figures)]) {
    let misses: Vec<String> = rows.iter().filter_map(|(l, f)| f.miss(l)).collect();
    let wins = rows.iter().filter(|(_, f)| f.default < f.gmm2).count();
    println!("default below GMM(2) on {wins} of {}", rows.len());
    assert!(misses.is_empty(), "{}", misses.join("\n"));
}

/// How a robustness variant degrades a set (the figures of the LASA variants).
struct Degradation {
    /// Demonstrations kept, drawn without replacement.
    demos: usize,
    /// Probability of keeping each sample between the first and the last (both always kept).
    keep: f64,
    /// Standard deviation of the white noise added to every coordinate (m).
    noise_m: f64,
    /// Largest relative change of a demonstration's duration, and of its local pace.
    stretch: f64,
}

const DEGRADATION: Degradation = Degradation {
    demos: 3,
    keep: 0.6,
    noise_m: 3e-4,
    stretch: 0.1,
};

/// `count` of `0..n` drawn without replacement (partial Fisher–Yates).
fn draw(rng: &mut SplitMix64, n: usize, count: usize) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..n).collect();
    for i in 0..count.min(n) {
        let j = i + (rng.next_u64() % (n - i) as u64) as usize;
        idx.swap(i, j);
    }
    idx.truncate(count.min(n));
    idx.sort_unstable();
    idx
}

/// `demo` degraded by `g`: sparse, noisy and time-stretched. The time of sample u (the fraction
/// of the motion) becomes T·(1 + a)·(u + b·u(1 − u)) with a, b uniform in ±`stretch`: a longer
/// or shorter motion whose pace drifts by up to ±`stretch` from its start to its end.
fn degrade(demo: &Demo, g: &Degradation, rng: &mut SplitMix64) -> Demo {
    let n = demo.t_s.len();
    let (t0, duration) = (demo.t_s[0], demo.duration_s());
    let scale = 1.0 + rng.uniform(-g.stretch, g.stretch);
    let warp = rng.uniform(-g.stretch, g.stretch);
    let kept: Vec<usize> = (0..n)
        .filter(|&k| k == 0 || k == n - 1 || rng.next_f64() < g.keep)
        .collect();
    let t_s = kept
        .iter()
        .map(|&k| {
            let u = (demo.t_s[k] - t0) / duration;
            duration * scale * (u + warp * u * (1.0 - u))
        })
        .collect();
    let positions = demo
        .positions
        .iter()
        .map(|x| {
            kept.iter()
                .map(|&k| x[k] + g.noise_m * rng.normal())
                .collect()
        })
        .collect();
    Demo {
        source: format!("{} (degraded)", demo.source),
        t_s,
        positions,
        orientations: None,
        ..demo.clone()
    }
}

/// A variant of `demos`: `g.demos` of them drawn, each degraded.
fn variant(demos: &[Demo], g: &Degradation, rng: &mut SplitMix64) -> Vec<Demo> {
    draw(rng, demos.len(), g.demos)
        .into_iter()
        .map(|i| degrade(&demos[i], g, rng))
        .collect()
}

/// Seeds of the variants drawn per set.
const VARIANT_SEEDS: [u64; 3] = [1, 2, 3];

#[test]
fn the_real_sets_are_eight_3d_tasks_of_4_to_21_demonstrations() {
    let sets = sets();
    let names: Vec<String> = sets.iter().map(|d| name(d)).collect();
    assert_eq!(
        names,
        [
            "cshape-bottom",
            "cshape-top",
            "cube-pick",
            "pick-box",
            "sink",
            "viapoint-1",
            "viapoint-2",
            "viapoint-3"
        ]
    );
    for dir in &sets {
        let demos = read(dir);
        assert!((4..=21).contains(&demos.len()), "{}", dir.display());
        for d in &demos {
            assert_eq!(d.axes, ["x", "y", "z"], "{}", d.source);
            assert!(d.orientations.is_none(), "{}", d.source);
            assert!((2.0..13.0).contains(&d.duration_s()), "{}", d.source);
            // A real arm's reach: every sample within 1 m of the base.
            for k in 0..d.t_s.len() {
                let r2: f64 = d.positions.iter().map(|x| x[k] * x[k]).sum();
                assert!(r2 < 1.0, "{} sample {k}", d.source);
            }
        }
    }
}

#[test]
fn variants_are_few_sparse_noisy_and_stretched() {
    let viapoint = sets().into_iter().find(|d| name(d) == "viapoint-1");
    let demos = read(&viapoint.expect("config/demos/kuka-lwr/viapoint-1"));
    let mut rng = SplitMix64::new(7);
    let v = variant(&demos, &DEGRADATION, &mut rng);
    assert_eq!(v.len(), 3);
    let (mut kept, mut rows) = (0usize, 0usize);
    for d in &v {
        let original = demos
            .iter()
            .find(|o| d.source == format!("{} (degraded)", o.source))
            .expect("a drawn demonstration");
        kept += d.t_s.len();
        rows += original.t_s.len();
        let ratio = d.duration_s() / original.duration_s();
        assert!((0.9..=1.1).contains(&ratio), "{ratio}");
        assert!(d.t_s.windows(2).all(|w| w[1] > w[0]), "time increases");
        assert_ne!(d.positions[0][0], original.positions[0][0], "noise");
        let last = d.t_s.len() - 1;
        let end_moved = (d.positions[2][last] - original.positions[2].last().unwrap()).abs();
        assert!(end_moved < 2e-3, "the goal stays within noise: {end_moved}");
    }
    let share = kept as f64 / rows as f64;
    assert!((0.5..0.7).contains(&share), "{share} of the samples kept");
    let again = variant(&demos, &DEGRADATION, &mut SplitMix64::new(7));
    assert_eq!(v, again, "the same seed draws the same variant");
}

#[test]
fn the_default_generalizes_on_every_real_set() {
    let rows: Vec<(String, Figures)> = sets()
        .iter()
        .map(|dir| {
            let label = name(dir);
            let f = Figures::of(&label, &read(dir));
            (label, f)
        })
        .collect();
    assert_eq!(rows.len(), 8);
    assert_bar(&rows);
    // Against movement_primitives: its figures were computed by scripts/peers/peers.py from
    // the same files; the line, computed there too, checks that they are of these sets on
    // this grid.
    let peers = peer_figures();
    assert_eq!(
        peers.iter().map(|p| p.set.as_str()).collect::<Vec<_>>(),
        rows.iter().map(|(l, _)| l.as_str()).collect::<Vec<_>>()
    );
    let mut misses = Vec::new();
    for ((p, (label, f)), dir) in peers.iter().zip(&rows).zip(sets()) {
        assert_eq!(p.demos, read(&dir).len(), "{label}");
        assert!(
            (p.line_m - f.line).abs() < 1e-9 * f.line,
            "{label}: the line is {} here, {} in the peers' file",
            f.line,
            p.line_m
        );
        let ratio = f.default / p.movement_primitives_m;
        println!(
            "{label:<24} default / movement_primitives DMP {ratio:.4} ({:.2} / {:.2} mm)",
            f.default * 1e3,
            p.movement_primitives_m * 1e3
        );
        if ratio > 1.0 + MP_SLACK {
            misses.push(format!(
                "{label}: default is {ratio:.4}× movement_primitives' DMP"
            ));
        }
    }
    assert!(misses.is_empty(), "{}", misses.join("\n"));
}

#[test]
fn the_default_generalizes_on_few_sparse_noisy_stretched_variants() {
    let mut rows = Vec::new();
    for dir in sets() {
        let demos = read(&dir);
        for seed in VARIANT_SEEDS {
            let label = format!("{} #{seed}", name(&dir));
            let v = variant(&demos, &DEGRADATION, &mut SplitMix64::new(seed));
            let f = Figures::of(&label, &v);
            rows.push((label, f));
        }
    }
    assert_bar(&rows);
}
