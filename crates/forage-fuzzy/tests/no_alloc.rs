//! `Engine::process` and `Compiled::process` must not touch the heap: a counting global allocator checks it.
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use forage_fuzzy::Engine;

/// Counts allocations made by the current test binary.
struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        // SAFETY: forwarding the caller's layout to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` was allocated by `System` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The counter is global and tests run on parallel threads: each test holds this
/// for its whole run so no other test's allocations land in its window.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// The shipped rule base.
fn paper() -> Engine {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../rules/paper.fll");
    Engine::from_fll(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// 1,000 input rows sweeping every input across its range.
fn inputs() -> Vec<[f64; 5]> {
    (0..1000)
        .map(|k| {
            let t = k as f64 / 1000.0;
            [4.0 * t, 4.0 * (1.0 - t), 0.3 + t, 6.0 * t, 6.0 * t - 3.0]
        })
        .collect()
}

/// Allocations made while `f` runs; returns the count after `f` too.
fn allocations_during(f: impl FnOnce()) -> (usize, usize) {
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    f();
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    (after - before, after)
}

#[test]
fn process_allocates_nothing() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let e = paper();
    let mut s = e.scratch();
    let mut y = [0.0; 2];
    let inputs = inputs();
    let (n, after) = allocations_during(|| {
        let mut acc = 0.0;
        for x in &inputs {
            e.process(&mut s, x, &mut y);
            acc += y[0] + y[1] + e.firing_strengths(&s)[3];
        }
        std::hint::black_box(acc);
    });
    assert_eq!(n, 0, "process allocated {n} times");
    // The counter works: a Vec allocates.
    let v = std::hint::black_box(vec![1u8; 16]);
    assert!(ALLOCATIONS.load(Ordering::SeqCst) > after);
    drop(v);
}

#[test]
fn compiled_process_allocates_nothing() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let c = paper().compile();
    let mut s = c.scratch();
    let mut y = [0.0; 2];
    let inputs = inputs();
    let (n, _) = allocations_during(|| {
        let mut acc = 0.0;
        for x in &inputs {
            c.process(&mut s, x, &mut y);
            acc += y[0] + y[1];
        }
        std::hint::black_box(acc);
    });
    assert_eq!(n, 0, "compiled process allocated {n} times");
}
