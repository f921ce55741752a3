//! One trait for every closed-form impact-force method (KAM, the Hertz drop, Jenkins' P1 and
//! P2, a full-model sweep table), so that a prediction, a comparison column or a sizing swaps
//! one for another: each gives the peak dynamic force above static of one case and of a batch
//! (the batch without allocation), says where it is not valid, and states its own relative
//! error against the full model where that is known.

use crate::methods::{self, JenkinsTrack};
use crate::{Calibration, ImpactInput};

/// A method that predicts the peak dynamic force of a flat impact, N above the static load.
pub trait ImpactMethod: Send + Sync {
    /// The method's name in tables and options (`kam`, `hertz-drop`, ...).
    fn name(&self) -> &str;

    /// The peak dynamic force of one case, N.
    fn f_max(&self, c: &ImpactInput) -> f64;

    /// The peak dynamic force of every case into `out` (one value per case), N.
    fn f_max_batch(&self, cases: &[ImpactInput], out: &mut [f64]) {
        for (c, f) in cases.iter().zip(out.iter_mut()) {
            *f = self.f_max(c);
        }
    }

    /// Why the method is not valid for the case (empty where it is): outside a calibrated
    /// domain, outside a table.
    fn violations(&self, _c: &ImpactInput) -> Vec<String> {
        Vec::new()
    }

    /// The method's own relative error against the full model at the case, where known.
    fn relative_error(&self, _c: &ImpactInput) -> Option<f64> {
        None
    }
}

impl ImpactMethod for Calibration {
    fn name(&self) -> &str {
        "kam"
    }
    fn f_max(&self, c: &ImpactInput) -> f64 {
        Calibration::f_max(self, c)
    }
    fn f_max_batch(&self, cases: &[ImpactInput], out: &mut [f64]) {
        Calibration::f_max_batch(self, cases, out)
    }
    fn violations(&self, c: &ImpactInput) -> Vec<String> {
        self.domain.violations(c)
    }
    fn relative_error(&self, _c: &ImpactInput) -> Option<f64> {
        Some(self.quality.rms_rel)
    }
}

/// The Hertz constant C_H of the wheel–rail contact, N/m^1.5.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HertzConstant {
    /// One value for every case (a configured contact).
    Given(f64),
    /// Steel on steel with the case's wheel radius: C_H = (4/3) E* √R_W.
    Steel,
}

impl HertzConstant {
    pub fn of(self, c: &ImpactInput) -> f64 {
        match self {
            HertzConstant::Given(ch) => ch,
            HertzConstant::Steel => {
                4.0 / 3.0 * crate::kam::STEEL_CONTACT_MODULUS * c.wheel_radius.sqrt()
            }
        }
    }
}

/// The Hertz drop impact of the unsprung mass: the kinematic approach velocity V sin θ_F, or
/// that capped by the free fall.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HertzDrop {
    /// The unsprung mass μ, kg.
    pub mass: f64,
    pub hertz: HertzConstant,
    pub capped: bool,
}

impl ImpactMethod for HertzDrop {
    fn name(&self) -> &str {
        if self.capped {
            "hertz-drop-capped"
        } else {
            "hertz-drop"
        }
    }
    fn f_max(&self, c: &ImpactInput) -> f64 {
        methods::hertz_drop(
            self.hertz.of(c),
            self.mass,
            methods::drop_velocity(c, self.mass, self.capped),
        )
    }
}

/// Jenkins et al. (1974): the high-frequency force P1 (`p2 = false`) or the low-frequency P2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jenkins {
    pub mass: f64,
    pub hertz: HertzConstant,
    pub track: JenkinsTrack,
    pub p2: bool,
}

impl ImpactMethod for Jenkins {
    fn name(&self) -> &str {
        if self.p2 {
            "jenkins-p2"
        } else {
            "jenkins-p1"
        }
    }
    fn f_max(&self, c: &ImpactInput) -> f64 {
        if self.p2 {
            methods::jenkins_p2(c, self.mass, &self.track)
        } else {
            methods::jenkins_p1(c, self.mass, self.hertz.of(c), &self.track)
        }
    }
}

/// What the methods other than KAM need: the unsprung mass, the contact and Jenkins' track.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vehicle {
    pub mass: f64,
    pub hertz: HertzConstant,
    /// None where the track is not discrete (Jenkins' parameters are not derived).
    pub track: Option<JenkinsTrack>,
}

impl crate::Method {
    /// The method as an [`ImpactMethod`] (KAM with `cal`; None for Jenkins without a track).
    pub fn build<'a>(
        self,
        cal: &'a Calibration,
        v: &Vehicle,
    ) -> Option<Box<dyn ImpactMethod + 'a>> {
        use crate::Method as M;
        Some(match self {
            M::Kam => Box::new(cal),
            M::HertzDrop | M::HertzDropCapped => Box::new(HertzDrop {
                mass: v.mass,
                hertz: v.hertz,
                capped: self == M::HertzDropCapped,
            }),
            M::JenkinsP1 | M::JenkinsP2 => Box::new(Jenkins {
                mass: v.mass,
                hertz: v.hertz,
                track: v.track?,
                p2: self == M::JenkinsP2,
            }),
        })
    }
}

impl<T: ImpactMethod + ?Sized> ImpactMethod for &T {
    fn name(&self) -> &str {
        (**self).name()
    }
    fn f_max(&self, c: &ImpactInput) -> f64 {
        (**self).f_max(c)
    }
    fn f_max_batch(&self, cases: &[ImpactInput], out: &mut [f64]) {
        (**self).f_max_batch(cases, out)
    }
    fn violations(&self, c: &ImpactInput) -> Vec<String> {
        (**self).violations(c)
    }
    fn relative_error(&self, c: &ImpactInput) -> Option<f64> {
        (**self).relative_error(c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Method;

    #[test]
    fn every_method_through_the_trait_equals_its_formula() {
        let cal = Calibration::reference();
        let c = ImpactInput::chord(100.0 / 3.6, 0.06, 0.46, 100e3);
        let v = Vehicle {
            mass: 1000.0,
            hertz: HertzConstant::Steel,
            track: Some(JenkinsTrack::UK),
        };
        let ch = HertzConstant::Steel.of(&c);
        let want = [
            cal.f_max(&c),
            methods::hertz_drop(ch, 1000.0, methods::drop_velocity(&c, 1000.0, false)),
            methods::hertz_drop(ch, 1000.0, methods::drop_velocity(&c, 1000.0, true)),
            methods::jenkins_p1(&c, 1000.0, ch, &JenkinsTrack::UK),
            methods::jenkins_p2(&c, 1000.0, &JenkinsTrack::UK),
        ];
        for ((name, m), w) in Method::ALL.iter().zip(want) {
            let b = m.build(&cal, &v).unwrap();
            assert_eq!(b.name(), *name);
            // The same arithmetic: bit for bit.
            assert_eq!(b.f_max(&c), w, "{name}");
            let mut out = [0.0; 2];
            b.f_max_batch(&[c, c], &mut out);
            assert_eq!(out, [w, w]);
        }
        // Without a track Jenkins is not available; KAM states its domain and error.
        let none = Vehicle { track: None, ..v };
        assert!(Method::JenkinsP1.build(&cal, &none).is_none());
        assert!(
            cal.violations(&ImpactInput::chord(200.0 / 3.6, 0.06, 0.46, 100e3))
                .len()
                == 1
        );
        assert_eq!(
            ImpactMethod::relative_error(&cal, &c),
            Some(cal.quality.rms_rel)
        );
    }
}
