//! `Structure::step` does not allocate (counting global allocator; this file holds one test so
//! that no other test allocates at the same time).

use paradyn_canopy::{CanopyMesh, CanopyParams, LineParams, Loads, State, StepInput, Structure};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        System.alloc(l)
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        System.dealloc(p, l)
    }
}

#[global_allocator]
static A: Counting = Counting;

/// The default DGB (membranes with wrinkling and damping, tapes, subcycled lines) under a
/// pressure with the implicit normal damping on and a prescribed attachment: every branch of
/// the step.
#[test]
fn step_does_not_allocate() {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    pool.install(|| {
        let (c, l) = (CanopyParams::default(), LineParams::default());
        let m = CanopyMesh::generate(&c, &l);
        let s = Structure::dgb(&m, &c, &l).unwrap();
        assert!(s.fast_segments() > 0);
        let mut st = State::at_rest(&m.inflated);
        let mut loads = Loads::zeros(&s);
        loads.pressure.iter_mut().for_each(|p| *p = 100.0);
        loads.enable_damping(s.nodes());
        for i in (0..s.nodes()).step_by(2) {
            loads.damping[i] = 0.01;
            loads.damping_normal[i] = [0.0, 0.0, 1.0];
        }
        let input = StepInput {
            dt: s.stable_dt(),
            gravity: [0.0, 0.0, -9.81],
            attachment: Some(([0.0; 3], [0.0; 3])),
        };
        let mut ws = s.workspace();
        s.start(&mut st, &loads, &input, &mut ws);
        // Warm up the pool: a worker's first jobs (and first steals) allocate its deque and
        // thread-locals.
        for _ in 0..5 {
            s.step(&mut st, &loads, &input, &mut ws);
        }
        // Four batches of five steps. An allocation made by `step` shows in every batch; the
        // pool's own (a work-stealing deque growing when the machine is busy and jobs pile
        // up before a worker wakes) is occasional, so the quietest batch must be zero.
        let counts: Vec<usize> = (0..4)
            .map(|_| {
                let before = ALLOCS.load(Ordering::SeqCst);
                for _ in 0..5 {
                    let r = s.step(&mut st, &loads, &input, &mut ws);
                    assert!(r.non_finite_node.is_none() && r.substeps > 1);
                }
                ALLOCS.load(Ordering::SeqCst) - before
            })
            .collect();
        assert_eq!(
            counts.iter().min(),
            Some(&0),
            "allocations per batch of 5 steps: {counts:?}"
        );
    });
}
