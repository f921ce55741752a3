//! Vehicle models above the rail (MODEL.md §1): their masses, suspensions, constant loads and
//! wheels, as local DOFs that the assembly appends after the track.
//!
//! - `four-mass`: m1 (contact mass) – k12 – m2 (wheelset) – k23 – m3 (¼ bogie) – k34 – m4 (⅛ car
//!   body), m4 derived from the static wheel load P0 (seed).
//! - `single-mass`: the benchmark papers' vehicle: m1 alone, carrying the constant force
//!   P0 − m1 g.
//! - `bogie`: two wheels on the same rail, `wheelbase` apart, under a rigid half bogie (mass
//!   2 m3, pitch inertia J) that carries 2 m4 of car body on 2 k34 (each wheel's share of the
//!   four-mass model, so each wheel carries P0 statically). Nielsen (2008) found this closest
//!   to field data among simple vehicles.

/// A suspension element between local DOFs: compression Σ coef·q.
#[derive(Clone, Debug, PartialEq)]
pub struct Suspension {
    pub dofs: Vec<usize>,
    pub coef: Vec<f64>,
    pub stiffness: f64,
    pub damping: f64,
}

/// A wheel: its contact-mass DOF and its position behind the leading wheel (≤ 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelSeat {
    pub dof: usize,
    pub offset: f64,
}

/// The vehicle in local DOFs 0..n.
#[derive(Clone, Debug, PartialEq)]
pub struct VehicleLayout {
    /// Mass (or pitch inertia) of each DOF.
    pub inertia: Vec<f64>,
    /// Constant external force on each DOF (gravity and, for the single mass, the carried load).
    pub load: Vec<f64>,
    pub suspensions: Vec<Suspension>,
    pub wheels: Vec<WheelSeat>,
    /// DOFs reported as z1..z4 in the outputs (contact mass, wheelset, bogie, car body).
    pub reported: [Option<usize>; 4],
    /// Names of the DOFs, for messages.
    pub names: Vec<&'static str>,
}

impl VehicleLayout {
    pub fn dofs(&self) -> usize {
        self.inertia.len()
    }

    /// Total weight the rail carries, N (the sum of the constant loads).
    pub fn weight(&self) -> f64 {
        -self.load.iter().sum::<f64>()
    }
}
