//! Time per step of a network the size of the thesis's reduced Mexican system (Ch. 5): five
//! 13.8/400 kV unit transformers into the plant bus, a local load behind its own
//! transformer, three PI lines (TL1, TL2 towards BUS 2048, TL3 towards BUS 2989) with a
//! breaker at each end, two large-machine buses behind their transformers, two large loads:
//! 20 three-phase buses, 60 nodes, 7 devices. In `full_step`, `network_only` and `run_1.5s`
//! the 7 devices are stand-in Norton devices with fixed sinusoidal injections (the network's
//! own cost, without machine dynamics).
//!
//! Reported in one run so the ratios hold on a noisy machine:
//! - `full_step`: `Simulation::step` (devices, events, probes, checks, network);
//! - `network_only`: history, right-hand side, solve and branch update, no devices;
//! - `linear_solve/{sparse,triangular,inverse,faer}`: the factorized solve alone, per method;
//! - `full_step_7_machines`, `run_1.5s_7_machines`: the same with `SynchronousMachine`
//!   (Table 5.1 data, constant Efd and Pm) as the seven devices, in a
//!   `Simulation<SynchronousMachine>` as the sweep runs them (machines stepped side by side);
//! - `full_step_7_machines_with_controls`: the same machines with the thesis units' controls
//!   (SCRX exciter, mechanical-hydraulic governor and hydro turbine, Tables 5.2-5.5), which is
//!   what the "7 machines with controls" asks for;
//! - `run_1.5s`: a whole 1.5 s run at 50 µs (30 000 steps) from the steady-state start,
//!   including a three-phase fault at 0.1 s cleared by tripping TL1 (two new topologies).
//!
//! The target, the controlled step over the sparse solve, is also measured as one
//! ratio in alternating short rounds, which holds better on a shared machine than two rows of
//! this bench: `cargo bench -p emt-core --bench step_ratio`.
//!
//! `cargo bench -p emt-core --bench step`

#[path = "support/cpu_time.rs"]
mod cpu_time;
#[path = "support/network_case.rs"]
mod network_case;

use std::hint::black_box;

use criterion::measurement::Measurement;
use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use emt_core::network::SolveMethod;

use cpu_time::ThreadCpu;
use network_case::{
    build, build_with_controlled_machines, build_with_machines, schedule_fault_and_trip,
    thesis_unit_controls,
};

fn bench_wall(c: &mut Criterion) {
    bench(c, "step_wall");
}

fn bench_cpu(c: &mut Criterion<ThreadCpu>) {
    bench(c, "step_cpu");
}

fn bench<M: Measurement>(c: &mut Criterion<M>, name: &str) {
    let mut g = c.benchmark_group(name);
    let probe = build(SolveMethod::Sparse);
    eprintln!(
        "bench network: {} unknown node voltages, {} nonzeros in the sparse LU factors (dense: {})",
        probe.sim.unknown_count(),
        probe.sim.factor_nonzeros(),
        probe.sim.unknown_count().pow(2)
    );

    let mut sim = build(SolveMethod::Sparse).sim;
    g.bench_function("full_step", |b| b.iter(|| sim.step().expect("steady run")));
    let mut sim = build(SolveMethod::Sparse).sim;
    g.bench_function("network_only", |b| {
        b.iter(|| sim.network_step_only().expect("finite"))
    });
    for (name, m) in [
        ("sparse", SolveMethod::Sparse),
        ("triangular", SolveMethod::Triangular),
        ("inverse", SolveMethod::Inverse),
        ("faer", SolveMethod::Faer),
    ] {
        let mut sim = build(m).sim;
        g.bench_function(format!("linear_solve/{name}"), |b| {
            b.iter(|| black_box(sim.linear_solve_only()))
        });
    }
    let (mut sim, ..) = build_with_machines(SolveMethod::Sparse);
    g.bench_function("full_step_7_machines", |b| {
        b.iter(|| sim.step().expect("steady run"))
    });
    let (mut sim, ..) = build_with_controlled_machines(SolveMethod::Sparse, thesis_unit_controls);
    g.bench_function("full_step_7_machines_with_controls", |b| {
        b.iter(|| sim.step().expect("steady run"))
    });
    g.sample_size(10);
    g.bench_function("run_1.5s_7_machines/sparse", |b| {
        b.iter_batched(
            || {
                let (mut sim, fault, tl1) = build_with_machines(SolveMethod::Sparse);
                schedule_fault_and_trip(&mut sim, fault, tl1);
                sim
            },
            |mut sim| {
                sim.run_until(1.5).expect("run completes");
                sim
            },
            BatchSize::LargeInput,
        )
    });
    for (name, m) in [
        ("sparse", SolveMethod::Sparse),
        ("inverse", SolveMethod::Inverse),
    ] {
        g.bench_function(format!("run_1.5s/{name}"), |b| {
            b.iter_batched(
                || {
                    let mut case = build(m);
                    schedule_fault_and_trip(&mut case.sim, case.fault, case.tl1);
                    case.sim
                },
                |mut sim| {
                    sim.run_until(1.5).expect("run completes");
                    sim
                },
                BatchSize::LargeInput,
            )
        });
    }
    g.finish();
}

criterion_group!(wall, bench_wall);
criterion_group! {
    name = cpu;
    config = Criterion::default().with_measurement(ThreadCpu);
    targets = bench_cpu
}
criterion_main!(cpu, wall);
