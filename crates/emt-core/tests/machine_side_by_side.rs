//! A simulation steps its synchronous machines side by side (`injections_a` and
//! `accept_voltages` take each stage for two machines before the next stage, so that their
//! latencies overlap). That must be a reordering only: every machine ends each step with
//! exactly the state it reaches stepped on its own through `injection_a` and
//! `accept_voltage`. Checked bit for bit (every field of every machine, through its `Debug`
//! form, which prints each f64 as the shortest string that reads back to the same bits) over
//! a disturbance that moves every state: a deep, phase-shifting voltage sag with damped
//! (critical damping adjustment) steps at both of its edges, for an odd number of machines
//! of different data and controls, so that both the pairs and the machine left over run.

use emt_core::control::exciter::ExciterParams;
use emt_core::control::governor::GovernorParams;
use emt_core::control::{Ac1aParams, HydroTurbineParams, MechHydraulicParams, ScrxParams};
use emt_core::device::NortonDevice;
use emt_core::machine::{
    MachineBase, MachineControls, MachineData, OperatingPoint, SynchronousMachine,
};
use std::f64::consts::PI;

const STEP_S: f64 = 50e-6;

const BASE: MachineBase = MachineBase {
    s_base_va: 555e6,
    v_base_ll_v: 24e3,
    f0_hz: 60.0,
};

fn machines() -> Vec<SynchronousMachine> {
    let hydro = MachineControls {
        exciter: ExciterParams::Scrx(ScrxParams::thesis_table_5_2()),
        governor: GovernorParams::MechHydraulic(
            MechHydraulicParams::thesis_table_5_5(),
            HydroTurbineParams::thesis_tables_5_3_5_4(),
        ),
    };
    let ac1a = MachineControls {
        exciter: ExciterParams::Ac1a(Ac1aParams::thesis_table_4_2().expect("valid data")),
        governor: GovernorParams::Constant,
    };
    let op = |k: usize| OperatingPoint {
        v_mag_pu: 1.0 + 0.01 * k as f64,
        v_angle_rad: 0.1 * k as f64,
        p_pu: 0.45 + 0.04 * k as f64,
        q_pu: 0.1 + 0.03 * k as f64,
    };
    let units = [
        (MachineData::thesis_table_5_1(), hydro.clone()),
        (MachineData::thesis_table_4_1(), ac1a),
        (MachineData::thesis_table_5_1(), MachineControls::constant()),
        (MachineData::thesis_table_4_1(), MachineControls::constant()),
        (MachineData::thesis_table_5_1(), hydro.clone()),
        (MachineData::thesis_table_5_1(), hydro.clone()),
        (MachineData::thesis_table_5_1(), hydro),
    ];
    units
        .iter()
        .enumerate()
        .map(|(k, (data, controls))| {
            SynchronousMachine::new(data, BASE, controls, STEP_S, op(k)).expect("valid machine")
        })
        .collect()
}

/// Terminal voltage of machine `k` at step `n`: its operating point, sagging to 25 % with a
/// 30° phase jump between steps 400 and 1400.
fn voltage_v(k: usize, n: usize) -> [f64; 3] {
    let t = n as f64 * STEP_S;
    let sag = (400..1400).contains(&n);
    let (mag, shift) = if sag { (0.25, PI / 6.0) } else { (1.0, 0.0) };
    let vpk = BASE.v_base_ll_v * (2.0_f64 / 3.0).sqrt() * (1.0 + 0.01 * k as f64) * mag;
    let w = 2.0 * PI * BASE.f0_hz;
    [0.0, 1.0, 2.0].map(|p| vpk * (w * t + 0.1 * k as f64 + shift - p * 2.0 * PI / 3.0).cos())
}

fn same_bits(side: &[SynchronousMachine], alone: &[SynchronousMachine], n: usize) {
    for (k, (a, b)) in side.iter().zip(alone).enumerate() {
        assert_eq!(
            format!("{a:?}"),
            format!("{b:?}"),
            "machine {k} differs after step {n}"
        );
    }
}

#[test]
fn machines_stepped_side_by_side_keep_the_bits_of_machines_stepped_alone() {
    let mut side = machines();
    let mut alone = machines();
    let count = side.len();
    let mut inj_side = vec![[0.0; 3]; count];
    let mut v = vec![[0.0; 3]; count];
    for n in 1..=3000 {
        let t = n as f64 * STEP_S;
        // The network takes the steps right after the sag's edges as two half steps.
        let damped = n == 400 || n == 1400;
        if damped {
            side.iter_mut().for_each(|m| m.damp_next_step());
            alone.iter_mut().for_each(|m| m.damp_next_step());
        }
        SynchronousMachine::injections_a(&mut side, t, &mut inj_side);
        for (k, m) in alone.iter_mut().enumerate() {
            let inj = m.injection_a(t);
            assert_eq!(
                inj.map(f64::to_bits),
                inj_side[k].map(f64::to_bits),
                "injection of machine {k} at step {n}"
            );
        }
        if damped {
            for (k, (a, b)) in side.iter_mut().zip(&mut alone).enumerate() {
                let v_mid = voltage_v(k, n).map(|x| 0.9 * x);
                let (ia, ib) = (
                    a.mid_step_injection_a(v_mid, t - STEP_S / 2.0),
                    b.mid_step_injection_a(v_mid, t - STEP_S / 2.0),
                );
                assert!(ia.is_some(), "a damped step has a mid-step injection");
                assert_eq!(
                    ia.map(|i| i.map(f64::to_bits)),
                    ib.map(|i| i.map(f64::to_bits))
                );
            }
        }
        for (k, vk) in v.iter_mut().enumerate() {
            *vk = voltage_v(k, n);
        }
        SynchronousMachine::accept_voltages(&mut side, &v, t);
        for (m, &vk) in alone.iter_mut().zip(&v) {
            m.accept_voltage(vk, t);
        }
        same_bits(&side, &alone, n);
    }
    // The sag moved the rotors: the comparison above covered a transient, not a steady state.
    let swing = alone
        .iter()
        .map(|m| (m.omega_pu() - 1.0).abs())
        .fold(0.0, f64::max);
    assert!(
        swing > 1e-4,
        "the sag should swing the rotors ({swing:e} pu)"
    );
}
