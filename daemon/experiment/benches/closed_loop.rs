//! The paper's 40 s closed loop (controller + plant + setpoints at 1 kHz) on the simulated
//! clock, through the loop core: target ≤ 0.4 s of wall time (≥ 100× real time).

use criterion::{Criterion, criterion_group, criterion_main};
use lfd_experiment::{Experiment, TrackingConfig, run_tracking};
use lfd_loop::CoreSection;
use lfd_model::RobotSection;
use lfd_sim::PlantSection;

fn closed_loop(c: &mut Criterion) {
    let config = lfd_config::Config::load_for(None, Some("baxter-left")).unwrap();
    let model = config.robot.load_model::<7>(&config.source).unwrap();
    let plant = config.plant_params(&model).unwrap();
    let mut group = c.benchmark_group("closed_loop");
    group.sample_size(10);
    for (name, learning) in [
        ("paper_joints_40s_learning", true),
        ("paper_joints_40s_frozen", false),
    ] {
        let mut core = config.core_params(&model).unwrap();
        core.controller.learning = learning;
        let config = TrackingConfig::new(Experiment::PaperJoints, core, plant);
        group.bench_function(name, |b| b.iter(|| run_tracking(&model, &config).unwrap()));
    }
    group.finish();
}

criterion_group!(benches, closed_loop);
criterion_main!(benches);
