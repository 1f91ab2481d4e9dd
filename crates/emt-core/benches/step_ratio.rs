//! The speed target as one number: the whole step of the bench network with seven
//! controlled machines (`full_step_7_machines_with_controls` of `benches/step.rs`) over the
//! factorized sparse solve alone (`linear_solve/sparse`), target ≤ 3.
//!
//! Criterion measures each row for seconds on its own, so on a shared two-core machine a
//! burst of load on the other core lands on one row and not the other, and the ratio of two
//! rows moves by ±10 % from run to run. Here they are timed in alternating short rounds:
//! `ROUND` steps; the same with the machines taken one after another instead of side by side
//! (the baseline of `SynchronousMachine::accept_voltages`); the same with the machines boxed as
//! `dyn DynDevice` (the default device type of a `Simulation`, which a network of mixed device
//! types needs); `ROUND` solves; the network step without devices. Each step round's ratio is
//! taken against the two solve rounds around it: a burst slows neighbouring rounds alike, and
//! the median over the rounds discards the rest.
//!
//! `cargo bench -p emt-core --bench step_ratio`

#[path = "support/network_case.rs"]
#[allow(dead_code)] // the harness uses part of the shared bench network
mod network_case;

use std::hint::black_box;
use std::time::Instant;

use emt_core::network::SolveMethod;
use emt_core::simulation::BoxedDevice;

use network_case::{
    Alone, build, build_with_controlled_devices, build_with_controlled_machines,
    thesis_unit_controls,
};

/// Operations per timed round, and rounds.
const ROUND: usize = 500;
const ROUNDS: usize = 400;

fn ns_per_op(mut f: impl FnMut()) -> f64 {
    let t0 = Instant::now();
    for _ in 0..ROUND {
        f();
    }
    t0.elapsed().as_nanos() as f64 / ROUND as f64
}

fn percentile(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * p).round() as usize]
}

fn main() {
    // `cargo bench` passes `--bench`; `cargo test --benches` does not, and gets one quick round.
    let rounds = if std::env::args().any(|a| a == "--bench") {
        ROUNDS
    } else {
        1
    };
    let (mut machines, ..) =
        build_with_controlled_machines(SolveMethod::Sparse, thesis_unit_controls);
    let (mut alone, ..) =
        build_with_controlled_devices(SolveMethod::Sparse, thesis_unit_controls, Alone);
    let (mut boxed, ..) = build_with_controlled_devices(
        SolveMethod::Sparse,
        thesis_unit_controls,
        |m| -> BoxedDevice { Box::new(m) },
    );
    let mut solve = build(SolveMethod::Sparse).sim;
    let mut network = build(SolveMethod::Sparse).sim;
    // Ten thousand steps of warm-up; the steady run then stays in steady state throughout.
    for _ in 0..10_000 {
        machines.step().expect("steady run");
        alone.step().expect("steady run");
        boxed.step().expect("steady run");
    }
    let (mut step_ns, mut solve_ns, mut network_ns, mut ratio) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut alone_ns, mut alone_ratio) = (Vec::new(), Vec::new());
    let (mut boxed_ns, mut boxed_ratio) = (Vec::new(), Vec::new());
    let mut last_solve = ns_per_op(|| {
        black_box(solve.linear_solve_only());
    });
    for _ in 0..rounds {
        let s = ns_per_op(|| machines.step().expect("steady run"));
        let a = ns_per_op(|| alone.step().expect("steady run"));
        let b = ns_per_op(|| boxed.step().expect("steady run"));
        let l = ns_per_op(|| {
            black_box(solve.linear_solve_only());
        });
        let n = ns_per_op(|| network.network_step_only().expect("finite"));
        // The three step rounds sit between two solve rounds: their ratios are to the mean
        // of those.
        let solve_around = 0.5 * (last_solve + l);
        ratio.push(s / solve_around);
        alone_ratio.push(a / solve_around);
        boxed_ratio.push(b / solve_around);
        last_solve = l;
        alone_ns.push(a);
        boxed_ns.push(b);
        step_ns.push(s);
        solve_ns.push(l);
        network_ns.push(n);
    }
    let med = |v: &mut Vec<f64>| percentile(v, 0.5);
    println!(
        "step with 7 controlled machines: median {:.0} ns; sparse solve alone: {:.0} ns; \
         network step without devices: {:.0} ns",
        med(&mut step_ns),
        med(&mut solve_ns),
        med(&mut network_ns)
    );
    println!(
        "whole step / solve alone: median {:.2}x (10th-90th percentile of {} rounds of {}: \
         {:.2}-{:.2}x); target <= 3",
        med(&mut ratio),
        ratio.len(),
        ROUND,
        percentile(&mut ratio, 0.1),
        percentile(&mut ratio, 0.9)
    );
    println!(
        "baseline, the machines one after another: step median {:.0} ns, {:.2}x the solve",
        med(&mut alone_ns),
        med(&mut alone_ratio)
    );
    println!(
        "baseline, the machines boxed (dyn DynDevice): step median {:.0} ns, {:.2}x the solve",
        med(&mut boxed_ns),
        med(&mut boxed_ratio)
    );
}
