//! How a run hands its steps to front ends and collectors: each step's state goes to an
//! [`Observer`], which may stop the run; the solver itself writes nothing.
//!
//! A [`Step`] borrows the model, the state vectors and the contact patches, never the solver:
//! an observer (results collector, progress bar, impact recorder, detector emulation) is
//! written against the physics alone. Quantities that most observers need only at output
//! times (contact patch, rail deflection, longitudinal quantities) are computed on demand.

use crate::contact::{ContactPatch, Longitudinal};
use crate::model::Model;

/// Flow control returned by an observer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flow {
    Continue,
    Stop,
}

/// What a step hands to observers.
pub struct Step<'a> {
    pub index: usize,
    pub time: f64,
    pub wheel_position: f64,
    /// Contact force of the leading wheel, N.
    pub contact_force: f64,
    /// Contact force of every wheel on the rail (leading first), N.
    pub wheel_forces: &'a [f64],
    pub vehicle_displacement: [f64; 4],
    pub vehicle_velocity: [f64; 4],
    pub vehicle_acceleration: [f64; 4],
    /// Pad and ballast force of each sleeper of the model: track sleeper `first_sleeper + j`
    /// (a travelling window's; 0 without one).
    pub pad_forces: &'a [f64],
    pub ballast_forces: &'a [f64],
    pub first_sleeper: usize,
    /// Pad force of each sleeper of the model in the static state, or as it entered the window.
    pub static_pad_forces: &'a [f64],
    pub newton_iterations: usize,
    /// The model and the state at this step (displacements, velocities).
    pub model: &'a Model,
    pub u: &'a [f64],
    pub v: &'a [f64],
    /// The contact patch of each wheel (leading first).
    pub contacts: &'a [ContactPatch],
}

impl Step<'_> {
    /// Sliding velocity, creepage, friction force and torque, normal moment (MODEL.md §6).
    pub fn longitudinal(&self) -> Longitudinal {
        let m = self.model;
        let contact = &self.contacts[0];
        let Some((e0, _)) = contact.elements() else {
            return Longitudinal::default();
        };
        // Entry j of the contact block is w (even j) or θ (odd j) of node e0 + j/2.
        let qd = |j: usize| {
            let node = e0 + j / 2;
            let dof = if j.is_multiple_of(2) {
                m.rail_w[node]
            } else {
                m.rail_theta[node]
            };
            self.v[dof]
        };
        contact.longitudinal(qd, m.angular_velocity, m.section.head_height, m.friction)
    }

    /// Number of contact points carrying force, and the patch length (first to last), m.
    pub fn patch(&self) -> (usize, f64) {
        self.contacts[0].patch()
    }

    /// Rail deflection under the wheel centre (elastic plus the initial shape w0), m.
    pub fn rail_deflection(&self) -> f64 {
        let m = self.model;
        let x = self.wheel_position;
        let w0 = m.initial_deformation.as_ref().map_or(0.0, |p| p.eval(x).0);
        m.rail_deflection(self.u, x).0 + w0
    }

    /// Slope ∂w/∂x of the rail (elastic plus w0) under the wheel centre: positive when the
    /// rail rises in the direction of travel, so that the wheel meets it (the deviation angle
    /// Ψ of KAM, MODEL.md §9, is its arctangent).
    pub fn rail_slope(&self) -> f64 {
        let m = self.model;
        let x = self.wheel_position;
        let s0 = m.initial_deformation.as_ref().map_or(0.0, |p| p.eval(x).1);
        m.rail_deflection(self.u, x).1 + s0
    }
}

/// What an observer is told before the first step.
#[derive(Clone, Copy, Debug)]
pub struct RunStart<'a> {
    pub model: &'a Model,
    /// Steps the run will take if nothing stops it.
    pub steps: usize,
    pub time_step: f64,
    pub duration: f64,
}

/// How a run ended, told to the observer after the last step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunEnd {
    /// Every step was taken.
    Completed,
    /// The stop flag or an observer stopped the run.
    Stopped,
    /// The solver failed (the error is returned by the run).
    Failed,
}

/// Receives every step of a run: `start` once, `observe` for the static state and each step,
/// `finish` once, whatever the outcome.
pub trait Observer {
    fn start(&mut self, _run: &RunStart<'_>) {}
    fn observe(&mut self, step: &Step<'_>) -> Flow;
    fn finish(&mut self, _end: RunEnd) {}
}

/// Observes nothing (a run whose results are all that is wanted).
pub struct Silent;

impl Observer for Silent {
    fn observe(&mut self, _step: &Step<'_>) -> Flow {
        Flow::Continue
    }
}

/// Several observers in turn.
impl<A: Observer, B: Observer> Observer for (A, B) {
    fn start(&mut self, run: &RunStart<'_>) {
        self.0.start(run);
        self.1.start(run);
    }

    fn observe(&mut self, step: &Step<'_>) -> Flow {
        let a = self.0.observe(step);
        let b = self.1.observe(step);
        if a == Flow::Stop || b == Flow::Stop {
            Flow::Stop
        } else {
            Flow::Continue
        }
    }

    fn finish(&mut self, end: RunEnd) {
        self.0.finish(end);
        self.1.finish(end);
    }
}

impl<T: Observer + ?Sized> Observer for &mut T {
    fn start(&mut self, run: &RunStart<'_>) {
        (**self).start(run);
    }

    fn observe(&mut self, step: &Step<'_>) -> Flow {
        (**self).observe(step)
    }

    fn finish(&mut self, end: RunEnd) {
        (**self).finish(end);
    }
}
