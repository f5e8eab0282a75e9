//! The paper's 40 s closed loop (controller + plant + setpoints at 1 kHz) on the simulated
//! clock: target ≤ 0.4 s of wall time (≥ 100× real time), issue 4.

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use lfd_experiment::{Experiment, TrackingConfig, run_tracking};
use lfd_model::{ArmSpec, BaxterArm};

fn closed_loop(c: &mut Criterion) {
    let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/robots/baxter/baxter.urdf");
    let model = BaxterArm::from_urdf_file(&urdf, &ArmSpec::baxter_left()).unwrap();
    let mut group = c.benchmark_group("closed_loop");
    group.sample_size(10);
    for (name, learning) in [
        ("paper_joints_40s_learning", true),
        ("paper_joints_40s_frozen", false),
    ] {
        let config = TrackingConfig::new(Experiment::PaperJoints, learning);
        group.bench_function(name, |b| b.iter(|| run_tracking(&model, &config).unwrap()));
    }
    group.finish();
}

criterion_group!(benches, closed_loop);
criterion_main!(benches);
