//! The bench network's 1.5 s run with seven machines (fault on TL1 at 0.1 s, trip at 0.25 s),
//! outside criterion, for two uses:
//!
//! - instruction counts that hold on a loaded machine (divide by the 30 000 steps it prints):
//!   `valgrind --tool=callgrind --toggle-collect='*run_until*' target/release/examples/step_profile`;
//! - a fingerprint of the trajectory (`step_profile hash`): the node voltages of the named
//!   buses and every machine's δ, ω, id and iq at every step, folded into one 64-bit hash, to
//!   check that a speed-up left the arithmetic bit for bit as it was (or to see that it did
//!   not); `step_profile hash controls` does the same with the thesis units' controls
//!   (SCRX, hydro governor and turbine) on every machine.
//!
//! `cargo run --profile bench -p emt-core --example step_profile [hash]` (the bench profile:
//! release with line tables, so callgrind can attribute instructions to lines)

#[path = "../benches/support/network_case.rs"]
mod network_case;

use std::ops::ControlFlow;

use emt_core::network::SolveMethod;
use emt_core::simulation::{DeviceId, RunOutcome};

use network_case::{
    build_with_controlled_machines, build_with_machines, schedule_fault_and_trip,
    thesis_unit_controls,
};

const T_END_S: f64 = 1.5;

/// FNV-1a over the bits of one value.
fn fold(h: u64, x: f64) -> u64 {
    x.to_bits().to_le_bytes().iter().fold(h, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let hash = args.iter().any(|a| a == "hash");
    let (mut sim, fault, tl1) = if args.iter().any(|a| a == "controls") {
        build_with_controlled_machines(SolveMethod::Sparse, thesis_unit_controls)
    } else {
        build_with_machines(SolveMethod::Sparse)
    };
    schedule_fault_and_trip(&mut sim, fault, tl1);
    let mut buses: Vec<_> = ["BUS2000", "BUS2003", "BUS2048", "BUS2989", "SM1", "SM2"]
        .iter()
        .map(|n| n.to_string())
        .chain((1..=5).map(|k| format!("U{k}")))
        .chain((1..=3).flat_map(|k| [format!("TL{k}_S"), format!("TL{k}_R")]))
        .map(|n| {
            sim.network()
                .bus_by_name(&n)
                .expect("a bus of the bench case")
        })
        .collect();
    buses.dedup();
    let machines = sim.devices().len();
    let mut h = 0xcbf2_9ce4_8422_2325_u64;
    if hash {
        let outcome = sim
            .run_until_with(T_END_S, 1, |s| {
                for &b in &buses {
                    for v in s.bus_voltage_v(b) {
                        h = fold(h, v);
                    }
                }
                for k in 0..machines {
                    let m = s.device(DeviceId(k));
                    h = fold(h, m.delta_rad());
                    h = fold(h, m.omega_pu());
                    let (id, iq) = m.idq_pu();
                    h = fold(fold(h, id), iq);
                }
                ControlFlow::<()>::Continue(())
            })
            .expect("the run completes");
        assert!(matches!(outcome, RunOutcome::Completed));
    } else {
        sim.run_until(T_END_S).expect("the run completes");
    }
    let steps = (sim.t_s() / sim.step_s()).round();
    let m0 = sim.device(DeviceId(0));
    println!(
        "{steps} steps to t = {:.3} s; U1 δ = {:.12} rad, ω = {:.12} pu; stats {:?}",
        sim.t_s(),
        m0.delta_rad(),
        m0.omega_pu(),
        sim.solver_stats()
    );
    if hash {
        println!("trajectory hash {h:016x}");
    }
}
