//! A counting global allocator proves `push` never touches the heap (issue 8).
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may unwrap (docs/conventions.md)

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use mlp_infer::{BoundedNets, Estimator, Mlp2};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    // Only this test's thread counts: the harness's own threads may allocate meanwhile.
    static COUNTING: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

// SAFETY: forwards to the system allocator, only counting.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(std::cell::Cell::get) {
            ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

type Net = Mlp2<f32, 60, 10, 10, 1>;

#[test]
fn push_and_load_make_no_heap_allocation() {
    let bytes = common::thesis();
    let rect_bytes = common::model(&mlp_infer::testing::thesis_rect_specs(), &[], false);
    let reports: Vec<_> = (0..500).map(common::report).collect();
    let mut bad = reports[7];
    bad[3] = f32::NAN;

    COUNTING.with(|c| c.set(true));
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    let mut fixed = Estimator::<f32, (Net, Net, Net), 3>::from_safetensors(&bytes).unwrap();
    let mut bounded =
        Estimator::<f32, BoundedNets<f32, 4096, 64, 4, 3>, 4>::from_safetensors(&bytes).unwrap();
    let mut sum = 0.0f32;
    for r in &reports {
        for e in [fixed.push(r), bounded.push(r)]
            .into_iter()
            .flatten()
            .flatten()
        {
            sum += e.delta_rad.unwrap_or(0.0);
        }
    }
    assert!(fixed.push(&bad).is_err());
    fixed.reset();
    // Rectangular inputs are derived in place, in the ring: still no heap.
    let mut rect = Estimator::<f32, (Net, Net, Net), 3>::from_safetensors(&rect_bytes).unwrap();
    for r in &reports {
        if let Ok(Some(e)) = rect.push(r) {
            sum += e.delta_rad.unwrap_or(0.0);
        }
    }
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    // Control: the counter does see an allocation on this thread.
    let control = std::hint::black_box(Box::new(1u8));
    assert_eq!(ALLOCATIONS.load(Ordering::SeqCst), after + 1);
    drop(control);
    COUNTING.with(|c| c.set(false));
    assert_eq!(after - before, 0, "allocations during load/push/reset");
    assert!(sum.is_finite());
}
