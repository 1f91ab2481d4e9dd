//! Time per machine step (injection + accept_voltage: stator, rotor, swing equation, exciter,
//! governor), with the classical machine's step as the baseline in the same run. Measured in
//! the benchmarking thread's CPU time (as `benches/step.rs`), so that figures from the shared,
//! loaded machine measure the code rather than the run queue.
//!
//! `cargo bench -p emt-core --bench machine_step`

#[path = "support/cpu_time.rs"]
mod cpu_time;

use cpu_time::ThreadCpu;
use criterion::{Criterion, criterion_group, criterion_main};
use emt_core::control::exciter::ExciterParams;
use emt_core::control::governor::GovernorParams;
use emt_core::control::{Ac1aParams, HydroTurbineParams, MechHydraulicParams, ScrxParams};
use emt_core::device::NortonDevice;
use emt_core::machine::{
    ClassicalData, ClassicalMachine, MachineBase, MachineControls, MachineData, OperatingPoint,
    SynchronousMachine,
};
use std::f64::consts::PI;
use std::hint::black_box;

const STEP_S: f64 = 50e-6;

fn voltages(base: &MachineBase, op: &OperatingPoint) -> Vec<[f64; 3]> {
    // One cycle of the operating point's terminal voltage, replayed (a whole number of steps
    // per cycle at 50 Hz, so the replay stays in phase with the machine).
    let n = (1.0 / base.f0_hz / STEP_S).round() as usize;
    assert!(
        (n as f64 * STEP_S * base.f0_hz - 1.0).abs() < 1e-9,
        "not a whole number of steps per cycle"
    );
    let vpk = base.v_base_ll_v * (2.0_f64 / 3.0).sqrt() * op.v_mag_pu;
    let w = 2.0 * PI * base.f0_hz;
    (1..=n)
        .map(|k| {
            let t = k as f64 * STEP_S;
            [0.0, 1.0, 2.0].map(|p| vpk * (w * t + op.v_angle_rad - p * 2.0 * PI / 3.0).cos())
        })
        .collect()
}

fn bench_device<D: NortonDevice>(
    c: &mut Criterion<ThreadCpu>,
    name: &str,
    mut d: D,
    v: &[[f64; 3]],
) {
    let mut k = 0usize;
    let mut t = 0.0;
    c.bench_function(name, |b| {
        b.iter(|| {
            t += STEP_S;
            let inj = d.injection_a(black_box(t));
            d.accept_voltage(black_box(v[k]), t);
            k = (k + 1) % v.len();
            black_box(inj)
        })
    });
}

fn machines(c: &mut Criterion<ThreadCpu>) {
    let base = MachineBase {
        s_base_va: 555e6,
        v_base_ll_v: 24e3,
        f0_hz: 50.0,
    };
    let op = OperatingPoint {
        v_mag_pu: 1.0,
        v_angle_rad: 0.2,
        p_pu: 0.7,
        q_pu: 0.25,
    };
    let v = voltages(&base, &op);
    let classical = ClassicalMachine::new(
        ClassicalData {
            xd_p_pu: 0.3,
            ra_pu: 0.003,
            x0_pu: 0.15,
            h_s: 3.5,
            d_pu: 0.0,
        },
        base,
        STEP_S,
        op,
    )
    .expect("valid data");
    bench_device(c, "classical machine step (baseline)", classical, &v);
    let plain = SynchronousMachine::new(
        &MachineData::thesis_table_4_1(),
        base,
        &MachineControls::constant(),
        STEP_S,
        op,
    )
    .expect("valid data");
    bench_device(
        c,
        "synchronous machine step, constant Efd and Pm",
        plain,
        &v,
    );
    let ac1a = SynchronousMachine::new(
        &MachineData::thesis_table_4_1(),
        base,
        &MachineControls {
            exciter: ExciterParams::Ac1a(Ac1aParams::thesis_table_4_2().expect("valid data")),
            governor: GovernorParams::Constant,
        },
        STEP_S,
        op,
    )
    .expect("valid data");
    bench_device(
        c,
        "synchronous machine step + AC1A (Table 4.1, 4.2)",
        ac1a,
        &v,
    );
    let hydro = SynchronousMachine::new(
        &MachineData::thesis_table_5_1(),
        base,
        &MachineControls {
            exciter: ExciterParams::Scrx(ScrxParams::thesis_table_5_2()),
            governor: GovernorParams::MechHydraulic(
                MechHydraulicParams::thesis_table_5_5(),
                HydroTurbineParams::thesis_tables_5_3_5_4(),
            ),
        },
        STEP_S,
        op,
    )
    .expect("valid data");
    seven_machines(c, &hydro, &v);
    bench_device(
        c,
        "synchronous machine step + SCRX + hydro governor (Tables 5.1-5.5)",
        hydro,
        &v,
    );
}

/// Seven machines in one step, as the simulation steps them (`injections_a`, then
/// `accept_voltages`: stage by stage across machines), against the same seven stepped one
/// after another through `injection_a` and `accept_voltage`.
fn seven_machines(c: &mut Criterion<ThreadCpu>, unit: &SynchronousMachine, v: &[[f64; 3]]) {
    let mut side_by_side = vec![unit.clone(); 7];
    let mut one_by_one = side_by_side.clone();
    let mut inj = vec![[0.0; 3]; 7];
    let mut vs = vec![[0.0; 3]; 7];
    let (mut k, mut t) = (0usize, 0.0);
    c.bench_function("seven machines (SCRX + hydro), side by side", |b| {
        b.iter(|| {
            t += STEP_S;
            SynchronousMachine::injections_a(&mut side_by_side, black_box(t), &mut inj);
            vs.fill(black_box(v[k]));
            SynchronousMachine::accept_voltages(&mut side_by_side, &vs, t);
            k = (k + 1) % v.len();
            black_box(&inj);
        })
    });
    let (mut k, mut t) = (0usize, 0.0);
    c.bench_function("seven machines (SCRX + hydro), one after another", |b| {
        b.iter(|| {
            t += STEP_S;
            for (m, i) in one_by_one.iter_mut().zip(&mut inj) {
                *i = m.injection_a(black_box(t));
            }
            for m in &mut one_by_one {
                m.accept_voltage(black_box(v[k]), t);
            }
            k = (k + 1) % v.len();
            black_box(&inj);
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().with_measurement(ThreadCpu);
    targets = machines
}
criterion_main!(benches);
