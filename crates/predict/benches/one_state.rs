//! Criterion: the hanging solve of one state (the default pullover held at a
//! hem corner), against the whole prediction set on one thread.

use criterion::{Criterion, criterion_group, criterion_main};
use drape_garment::{GarmentModel, GarmentSpec, HoldSpec, NodeId, Style};
use drape_physics::spring_model::HangParams;
use drape_predict::{Holds, predict, predict_state};

fn bench(c: &mut Criterion) {
    let spec = GarmentSpec::with_defaults(Style::Pullover);
    let model = GarmentModel::build(&spec).expect("the default pullover builds");
    let params = HangParams::default();
    c.bench_function("hang node:10 (hem corner)", |b| {
        b.iter(|| predict_state(&model, HoldSpec::Node(NodeId(10)), &params))
    });
    c.bench_function("prediction set, 20 states, one thread", |b| {
        b.iter(|| predict(&spec, Holds::Nodes, false))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);
