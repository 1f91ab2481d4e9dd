//! A machine stepped with each PSS/E control (EXDC2, SEXS, TGOV1, IEEEG1) makes no heap
//! allocation per step. Reference: the global allocator's own count (a counting allocator
//! wrapping System, as `simulation_no_alloc.rs`).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::f64::consts::PI;
use std::sync::atomic::{AtomicUsize, Ordering};

use emt_core::control::exciter::ExciterParams;
use emt_core::control::governor::GovernorParams;
use emt_core::control::{Exdc2Params, Ieeeg1Params, SexsParams, Tgov1Params};
use emt_core::device::NortonDevice;
use emt_core::machine::{
    MachineBase, MachineControls, MachineData, OperatingPoint, SynchronousMachine,
};

struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator unchanged; only counts calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn machine_steps_with_pss_e_controls_make_no_heap_allocation() {
    let sexs = ExciterParams::Sexs(SexsParams {
        ta_over_tb: 0.1,
        tb_s: 10.0,
        k: 100.0,
        te_s: 0.05,
        emin: 0.0,
        emax: 4.0,
    });
    let ieeeg1 = GovernorParams::Ieeeg1(Ieeeg1Params {
        k: 20.0,
        t1_s: 0.5,
        t2_s: 0.1,
        t3_s: 0.1,
        uo: 0.5,
        uc: -1.0,
        pmax: 1.0,
        pmin: 0.0,
        t_stage_s: [0.3, 7.0, 0.6, 0.4],
        k_hp: [0.3, 0.0, 0.0, 0.0],
        k_lp: [0.0, 0.7, 0.0, 0.0],
    });
    let exdc2 = ExciterParams::Exdc2(Exdc2Params::kundur_two_area().expect("valid data"));
    let tgov1 = GovernorParams::Tgov1(Tgov1Params::kundur_two_area());
    let base = MachineBase {
        s_base_va: 555e6,
        v_base_ll_v: 24e3,
        f0_hz: 60.0,
    };
    let op = OperatingPoint {
        v_mag_pu: 1.03,
        v_angle_rad: 0.35,
        p_pu: 0.78,
        q_pu: 0.2,
    };
    let step_s = 50e-6;
    // The counter counts: one allocation while counting is seen.
    COUNTING.with(|c| c.set(true));
    drop(std::hint::black_box(vec![0u8; 16]));
    COUNTING.with(|c| c.set(false));
    assert_eq!(ALLOCS.load(Ordering::Relaxed), 1);
    for (exciter, governor) in [(exdc2, ieeeg1), (sexs, tgov1)] {
        let controls = MachineControls { exciter, governor };
        let data = MachineData::thesis_table_4_1();
        let mut m =
            SynchronousMachine::new(&data, base, &controls, step_s, op).expect("valid machine");
        // A terminal voltage 5 % low, so the controls move (and their limits may act).
        let vpk = base.v_base_ll_v * (2.0_f64 / 3.0).sqrt() * 0.95 * op.v_mag_pu;
        let w = 2.0 * PI * base.f0_hz;
        ALLOCS.store(0, Ordering::Relaxed);
        COUNTING.with(|c| c.set(true));
        for k in 1..=2000 {
            let t = f64::from(k) * step_s;
            m.injection_a(t);
            let v = [0.0, 1.0, 2.0]
                .map(|p: f64| vpk * (w * t + op.v_angle_rad - p * 2.0 * PI / 3.0).cos());
            m.accept_voltage(v, t);
        }
        COUNTING.with(|c| c.set(false));
        assert_eq!(
            ALLOCS.load(Ordering::Relaxed),
            0,
            "allocations in the step loop"
        );
        assert!(m.efd_pu().is_finite() && m.pm_pu().is_finite());
    }
}
