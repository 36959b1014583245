//! Segments joined end to start into a [`Reference`].

use crate::error::{check_positive, Error, Result};
use crate::model::sizes::{PoseVector, DOF};
use crate::reference::{RefSample, Reference};

use super::Segment;

/// A sequence of segments that join end to start, with waypoint names.
///
/// Implements [`Reference`]: segment `k` covers `[t_k, t_k + T_k)`; after
/// the last segment the final pose is held at rest.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub(super) segments: Vec<Segment>,
    pub(super) starts: Vec<f64>,
    pub(super) names: Vec<String>,
    duration: f64,
    /// The whole plan's closed-loop minimum tension, when rule `taut` verified it.
    pub(super) verified_min: Option<f64>,
    /// The whole plan's closed-loop minimum cable tension on the elastic
    /// plant, when rule `level` verified it there.
    pub(super) verified_cable_min: Option<f64>,
    /// The plant the plan was verified on (rules `taut` and `level`).
    pub(super) verified_plant: Option<super::Verify>,
}

impl Plan {
    /// Joins `segments`; `names` (one per waypoint, `segments.len() + 1`)
    /// default to `w0, w1, ...`. Errors on an empty list, a wrong number of
    /// names, or a segment that does not start where the previous one ends
    /// (within 1e-9).
    pub fn new(segments: Vec<Segment>, names: Option<Vec<String>>) -> Result<Plan> {
        if segments.is_empty() {
            return Err(Error::invalid(
                "segments",
                "[]",
                "a plan needs at least one segment",
            ));
        }
        let names =
            names.unwrap_or_else(|| (0..=segments.len()).map(|i| format!("w{i}")).collect());
        if names.len() != segments.len() + 1 {
            return Err(Error::invalid(
                "names",
                names.len(),
                format!("needs one name per waypoint ({})", segments.len() + 1),
            ));
        }
        for k in 1..segments.len() {
            let gap = (segments[k].path.a - segments[k - 1].path.b).amax();
            if gap > 1e-9 {
                return Err(Error::invalid(
                    format!("segments[{k}]"),
                    format!("{:?}", <[f64; DOF]>::from(segments[k].path.a)),
                    format!(
                        "starts {gap:.3e} away from where segment {} ends, {:?}",
                        k - 1,
                        <[f64; DOF]>::from(segments[k - 1].path.b)
                    ),
                ));
            }
        }
        let mut starts = Vec::with_capacity(segments.len());
        let mut t = 0.0;
        for s in &segments {
            starts.push(t);
            t += s.duration;
        }
        Ok(Plan {
            segments,
            starts,
            names,
            duration: t,
            verified_min: None,
            verified_cable_min: None,
            verified_plant: None,
        })
    }

    /// The reference sampled every `dt` s from 0 to the end, as a closed
    /// loop at period `dt` sees it ([`crate::sim::step_count`] samples).
    ///
    /// Errors: `dt` not finite and > 0, too many samples, or more bytes
    /// than the log limit ([`crate::limits::check_log`]), checked before
    /// anything is allocated.
    pub fn sample_every(&self, dt: f64) -> Result<Vec<RefSample>> {
        check_positive("dt", dt)?;
        let n = crate::sim::step_count(self.duration, dt)?;
        crate::limits::check_log("dt", dt, n, std::mem::size_of::<RefSample>())?;
        Ok((0..n).map(|k| self.sample(k as f64 * dt)).collect())
    }

    /// The lowest closed-loop pair tension of the whole plan (N), as rule
    /// `taut` (or rule `level` with `verify = "rigid"`) verified it
    /// (default simulation options, rigid plant, the planning controller);
    /// `None` otherwise.
    pub fn verified_min_tension(&self) -> Option<f64> {
        self.verified_min
    }

    /// The lowest closed-loop cable tension of the whole plan (N) on the
    /// elastic plant, as rule `level` with `verify = "elastic"` verified it
    /// (the planning controller, [`super::verify`]); `None` otherwise.
    pub fn verified_min_cable_tension(&self) -> Option<f64> {
        self.verified_cable_min
    }

    /// The plant the plan was verified on in closed loop: `rigid` (rule
    /// `taut`, rule `level` with `verify = "rigid"`) or `elastic`; `None`
    /// when not verified.
    pub fn verified_plant(&self) -> Option<super::Verify> {
        self.verified_plant
    }

    /// The segments.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// Start time of each segment, s.
    pub fn start_times(&self) -> &[f64] {
        &self.starts
    }

    /// Waypoint names, `segments().len() + 1`.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Waypoint poses: the start of each segment and the end of the last.
    pub fn waypoints(&self) -> Vec<PoseVector> {
        let mut w: Vec<_> = self.segments.iter().map(|s| s.path.a).collect();
        w.push(self.segments[self.segments.len() - 1].path.b);
        w
    }
}

impl Reference for Plan {
    fn duration(&self) -> f64 {
        self.duration
    }

    fn sample(&self, t: f64) -> RefSample {
        let last = self.segments.len() - 1;
        if t >= self.duration {
            let s = &self.segments[last];
            return RefSample {
                q: s.path.b,
                payload: s.payload,
                segment: last,
                ..Default::default()
            };
        }
        let k = self.starts.partition_point(|&s| s <= t).max(1) - 1;
        let mut r = self.segments[k].sample(t - self.starts[k]);
        r.segment = k;
        r
    }

    fn segments(&self) -> usize {
        self.segments.len()
    }
}
#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::testing::*;

    #[test]
    fn plan_is_a_reference() {
        let robot = Robot::paper();
        let o = opts();
        let w = [
            v(0.6, 0.6, 0.6, 0.0),
            v(0.3, 0.4, 0.3, 0.1),
            v(0.8, 0.7, 0.35, 0.0),
        ];
        let s0 = Segment::plan(&robot, &w[0], &w[1], Payload::NONE, &o).unwrap();
        let s1 = Segment::plan(&robot, &w[1], &w[2], Payload::point(0.2), &o).unwrap();
        let plan = Plan::new(vec![s0.clone(), s1.clone()], None).unwrap();
        assert_eq!(plan.names(), ["w0", "w1", "w2"]);
        assert_eq!(Reference::segments(&plan), 2);
        assert_eq!(plan.duration(), s0.duration() + s1.duration());
        let r = plan.sample(0.5 * s0.duration());
        assert_eq!((r.segment, r.payload), (0, Payload::NONE));
        assert_eq!(r.q, s0.sample(0.5 * s0.duration()).q);
        let t = s0.duration() + 0.25 * s1.duration();
        let r = plan.sample(t);
        assert_eq!((r.segment, r.payload.mass), (1, 0.2));
        assert_eq!(r.qdd, s1.sample(t - s0.duration()).qdd);
        assert_eq!(plan.sample(s0.duration()).segment, 1);
        let end = plan.sample(plan.duration() + 1.0);
        assert_eq!(end.q, w[2]);
        assert_eq!((end.qd, end.qdd), (Vector4::zeros(), Vector4::zeros()));
        assert_eq!(plan.sample(-1.0).q, w[0]);
        // Segments that do not join are rejected.
        assert!(Plan::new(vec![s1.clone(), s0.clone()], None).is_err());
        assert!(Plan::new(vec![], None).is_err());
        // Sampling every dt: the closed loop's instants, bounded before allocating.
        let every = plan.sample_every(1e-3).unwrap();
        assert_eq!(
            every.len(),
            crate::sim::step_count(plan.duration(), 1e-3).unwrap()
        );
        assert_eq!(every[7], plan.sample(7e-3));
        for dt in [1e-12, 1e-300, 0.0, -1.0, f64::NAN] {
            assert!(plan.sample_every(dt).is_err(), "{dt}");
        }
        assert!(Plan::new(vec![s0], Some(vec!["a".into()])).is_err());
    }
}
