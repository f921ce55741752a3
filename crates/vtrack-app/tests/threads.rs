//! The thread promises as a compile test (argmin's `send_sync_test!`): what the sweep's
//! workers, the lockstep batches, the synthetic passages and Python's GIL-free calls move to
//! or share between threads must stay `Send` / `Sync`; a field that breaks it fails to build
//! here, not in a front end.

fn send<T: Send>() {}
fn sync<T: Sync>() {}
fn both<T: Send + Sync>() {}

#[test]
fn what_the_threads_share_stays_send_and_sync() {
    // One case per worker: moved to its thread.
    send::<vtrack_core::Simulation>();
    send::<vtrack_core::lockstep::Lockstep>();
    // Shared read-only by every worker.
    both::<vtrack_core::model::Model>();
    both::<vtrack_core::Valid>();
    both::<vtrack_core::RunOptions>();
    both::<vtrack_impact::Calibration>();
    both::<Box<dyn vtrack_impact::ImpactMethod>>();
    both::<vtrack_wayside::table::ForceTables>();
    sync::<vtrack_wayside::sizing::Sizer<'static>>();
    both::<vtrack_sweep::Sweep>();
    both::<vtrack_sweep::Options>();
    // The options and reports of the workflows (Python runs them without the GIL).
    both::<vtrack_app::run::Case>();
    both::<vtrack_app::sweep::Options>();
    both::<vtrack_app::wayside::size::SizeOptions>();
    both::<vtrack_app::wayside::synth::SynthOptions>();
    both::<vtrack_app::kam::PredictOptions>();
    both::<vtrack_app::track::ReceptanceOptions>();
    both::<vtrack_app::Error>();
    send::<vtrack_app::run::Finished>();
}
