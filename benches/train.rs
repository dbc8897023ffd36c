//! Wall time of a one-iteration training run at the default config, on all cores: the
//! evaluation of the initial policy on 5/7/9/11° (4 walks of 500 control steps), one ARS
//! iteration (N = 16 directions: 32 rollouts of 500 steps) and its evaluation (4 walks):
//! 40 walks, where each further iteration costs 36. The projected time of the 200-iteration
//! default run is therefore about 200 × 0.9 × the median.

use std::sync::atomic::AtomicBool;

use criterion::{Criterion, criterion_group, criterion_main};
use spotdog::config::Setup;
use spotdog::train;

fn one_iteration(c: &mut Criterion) {
    let mut setup = Setup::builtin();
    let mut t = setup.settings();
    t.set_total_iterations(1);
    setup.set_settings(t);
    let mut g = c.benchmark_group("ars");
    g.sample_size(10);
    g.bench_function("one_iteration_run_default_config", |b| {
        b.iter_batched(
            || {
                let dir = tempfile::tempdir().unwrap();
                train::start(&setup, dir.path()).unwrap();
                dir
            },
            |dir| {
                let stop = AtomicBool::new(false);
                let summary = train::run(&setup, dir.path(), &stop, &mut |_, _| {}).unwrap();
                assert_eq!(summary.log.len(), 2);
                dir
            },
            criterion::BatchSize::PerIteration,
        )
    });
    g.finish();
}

criterion_group!(train_bench, one_iteration);
criterion_main!(train_bench);
