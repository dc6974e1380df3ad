//! `Engine::process` and `Compiled::process` must not touch the heap: a counting global allocator checks it.
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use forage_fuzzy::Engine;

/// Counts the allocations made on a thread while it is watched.
struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Whether this thread's allocations count. Per thread, because the test
    /// harness's own threads allocate at any time (a finished test's report):
    /// counted globally, those made this test fail now and then on a busy
    /// machine. Const-initialised, with no destructor: reading it never allocates.
    static WATCHED: Cell<bool> = const { Cell::new(false) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if WATCHED.try_with(Cell::get).unwrap_or(false) {
            ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        }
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

/// Allocations this thread makes while `f` runs.
fn allocations_during(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    WATCHED.with(|w| w.set(true));
    f();
    WATCHED.with(|w| w.set(false));
    ALLOCATIONS.load(Ordering::SeqCst) - before
}

#[test]
fn process_allocates_nothing() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let e = paper();
    let mut s = e.scratch();
    let mut y = [0.0; 2];
    let inputs = inputs();
    let n = allocations_during(|| {
        let mut acc = 0.0;
        for x in &inputs {
            e.process(&mut s, x, &mut y);
            acc += y[0] + y[1] + e.firing_strengths(&s)[3];
        }
        std::hint::black_box(acc);
    });
    assert_eq!(n, 0, "process allocated {n} times");
    // The counter works: a Vec allocates.
    let v = allocations_during(|| drop(std::hint::black_box(vec![1u8; 16])));
    assert_eq!(v, 1);
}

#[test]
fn compiled_process_allocates_nothing() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let c = paper().compile();
    let mut s = c.scratch();
    let mut y = [0.0; 2];
    let inputs = inputs();
    let n = allocations_during(|| {
        let mut acc = 0.0;
        for x in &inputs {
            c.process(&mut s, x, &mut y);
            acc += y[0] + y[1];
        }
        std::hint::black_box(acc);
    });
    assert_eq!(n, 0, "compiled process allocated {n} times");
}
