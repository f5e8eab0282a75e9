//! One FGMM(2) learning of the benchmark's 5 synthetic demonstrations × 3 axes (the criterion
//! bench's `learn_5_demos_3_axes/fgmm2` input), for instruction counts under
//! `valgrind --tool=callgrind`, which do not depend on machine load:
//! `valgrind --tool=callgrind --callgrind-out-file=/dev/null target/release/examples/learn_once [N]`.

use lfd_motion::learning::{LearnOptions, Method, learn};
use lfd_motion::synth::synth_demos;

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let demos = synth_demos(1, 5);
    let opts = LearnOptions {
        method: Method::Fgmm,
        components: 2,
        ..Default::default()
    };
    for _ in 0..n {
        std::hint::black_box(learn(&demos, &opts).expect("learns"));
    }
}
