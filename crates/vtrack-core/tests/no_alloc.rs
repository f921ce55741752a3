//! The time loop allocates nothing (the project's rule "no allocation in the time loop"):
//! a counting global allocator watches `Simulation::advance` and the results observer over
//! a flat impact, including contact losses and support links changing state, and then the
//! same case stepped in lockstep with two others (`Lockstep::advance`: shared sweeps,
//! refactorisation and reclassification inside the loop). One test, so that nothing else
//! allocates while the counter is on.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use vtrack_core::lockstep::Lockstep;
use vtrack_core::{presets, results::ResultsCollector, Observer, RunError, Simulation};

struct Counting;
static COUNTING: AtomicBool = AtomicBool::new(false);
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every call is forwarded unchanged to the system allocator, which upholds the
// GlobalAlloc contract; the counter is a relaxed atomic with no effect on the memory.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: the caller's layout contract is passed on to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: ptr was allocated by System with this layout (every allocation is).
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: as for dealloc; the new size is the caller's, passed on.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn the_time_loop_does_not_allocate() {
    let mut c = presets::zygiene2015();
    c.simulation.time_step = 1e-5;
    c.simulation.duration = 0.075;
    c.contact.points = 401;
    // A sleeper with a 1 mm ballast gap ahead of the wheel: its link closes under the wheel and
    // stays closed for thousands of steps, so A is refactorised inside the loop too.
    let hanging = (c.start_position() / c.track.sleeper_spacing).round() as usize + 3;
    c.track
        .sleeper_overrides
        .push(vtrack_core::config::SleeperOverride {
            index: hanging,
            pad_gap: 0.0,
            ballast_gap: 1e-3,
            pad_stiffness: None,
            ballast_stiffness: None,
        });
    c.validate().unwrap();
    let hanging_case = c.clone();
    let mut sim = Simulation::new(&c.validate().unwrap()).unwrap();
    let mut res = ResultsCollector::new(&c, &sim.model, None);
    res.observe(&sim.view());
    let steps = vtrack_core::step_count(&c);
    COUNTING.store(true, Ordering::SeqCst);
    for _ in 0..steps {
        sim.advance().unwrap();
        res.observe(&sim.view());
    }
    COUNTING.store(false, Ordering::SeqCst);
    let n = ALLOCATIONS.load(Ordering::SeqCst);
    let out = res.finish(sim.stats(), 0.0, true);
    assert_eq!(
        out.summary.contact_loss_count, 1,
        "the run passes a flat impact"
    );
    assert_eq!(n, 0, "{n} allocations in {steps} steps");
    // Two factorisations before the loop (statics, dynamics); more happened inside it.
    assert!(sim.stats().refactorisations > 2, "{:?}", sim.stats());

    // The same case in lockstep with two cases of the plain track (which share sweeps).
    let mut plain = hanging_case.clone();
    plain.track.sleeper_overrides.clear();
    let mut faster = plain.clone();
    faster.vehicle.speed_kmh += 20.0;
    let mut sims: Vec<Simulation> = [hanging_case, plain, faster]
        .iter()
        .map(|c| Simulation::new(&c.validate().unwrap()).unwrap())
        .collect();
    let mut group = Lockstep::new(&sims);
    let running = vec![true; sims.len()];
    let mut out: Vec<Result<(), RunError>> = (0..sims.len()).map(|_| Ok(())).collect();
    ALLOCATIONS.store(0, Ordering::SeqCst);
    COUNTING.store(true, Ordering::SeqCst);
    for _ in 0..steps {
        group.advance(&mut sims, &running, &mut out);
        assert!(out.iter().all(|r| r.is_ok()));
    }
    COUNTING.store(false, Ordering::SeqCst);
    let n = ALLOCATIONS.load(Ordering::SeqCst);
    assert_eq!(n, 0, "{n} allocations in {steps} lockstep steps");
    assert!(
        sims[0].stats().refactorisations > 2,
        "{:?}",
        sims[0].stats()
    );
    assert!(
        sims[1].stats().lockstep_steps == steps,
        "{:?}",
        sims[1].stats()
    );
}
