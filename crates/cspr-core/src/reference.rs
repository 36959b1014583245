//! The reference a controller tracks: any source of Q*(t), Q*'(t), Q*''(t)
//! and the payload carried at time t.
//!
//! A planned scenario implements [`Reference`], and so does
//! [`SampledReference`], arrays sampled at the control rate that come from a
//! user's own planner.

use crate::dynamics::Payload;
use crate::error::{check_all_finite, Error, Result};
use crate::model::sizes::PoseVector;

/// One sample of a reference.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RefSample {
    /// Q*, m and rad.
    pub q: PoseVector,
    /// Q*', m/s and rad/s.
    pub qd: PoseVector,
    /// Q*'', m/s^2 and rad/s^2.
    pub qdd: PoseVector,
    /// The payload carried at this time.
    pub payload: Payload,
    /// Index of the segment this time falls in (0 for a single piece).
    pub segment: usize,
}

/// A reference trajectory defined on `[0, duration]`.
pub trait Reference {
    /// Length in time, s.
    fn duration(&self) -> f64;
    /// The sample at time `t` (s); `t` is clamped to `[0, duration]` by
    /// implementations, which hold the end pose after `duration`.
    fn sample(&self, t: f64) -> RefSample;
    /// Number of segments (1 for a single piece).
    fn segments(&self) -> usize {
        1
    }
}

/// A reference given as samples at a fixed period `dt`, one per control
/// step; between samples the previous sample is held (zero-order hold, as
/// the control loop sees it).
#[derive(Debug, Clone, PartialEq)]
pub struct SampledReference {
    dt: f64,
    samples: Vec<RefSample>,
}

impl SampledReference {
    /// Builds a sampled reference. Errors on an empty list, a non-positive
    /// or non-finite `dt`, a non-finite entry (named by row), or segment
    /// indices that decrease or reach the number of samples.
    pub fn new(dt: f64, samples: Vec<RefSample>) -> Result<Self> {
        crate::error::check_positive("dt", dt)?;
        if samples.is_empty() {
            return Err(Error::invalid("q_ref", "[]", "needs at least one sample"));
        }
        // The field names are formatted only for a failing row.
        let finite = |v: &PoseVector| v.iter().all(|x| x.is_finite());
        for (k, s) in samples.iter().enumerate() {
            let good = finite(&s.q)
                && finite(&s.qd)
                && finite(&s.qdd)
                && s.payload.mass.is_finite()
                && s.payload.mass >= 0.0;
            if !good {
                check_all_finite(&format!("q_ref[{k}]"), s.q.as_slice())?;
                check_all_finite(&format!("qd_ref[{k}]"), s.qd.as_slice())?;
                check_all_finite(&format!("qdd_ref[{k}]"), s.qdd.as_slice())?;
                crate::error::check_non_negative(&format!("payload[{k}]"), s.payload.mass)?;
            }
        }
        // Segment indices size the per-segment summary: each < n, and
        // non-decreasing, so there are at most n segments.
        let n = samples.len();
        let mut previous = 0;
        for (k, s) in samples.iter().enumerate() {
            if s.segment >= n || s.segment < previous {
                return Err(Error::invalid(
                    format!("segment[{k}]"),
                    s.segment,
                    format!(
                        "segment indices must be non-decreasing and < {n} (the number of samples); \
                         the previous one is {previous}"
                    ),
                ));
            }
            previous = s.segment;
        }
        Ok(SampledReference { dt, samples })
    }

    /// Sample period, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The samples.
    pub fn samples(&self) -> &[RefSample] {
        &self.samples
    }
}

impl Reference for SampledReference {
    fn duration(&self) -> f64 {
        self.dt * (self.samples.len() - 1) as f64
    }

    fn sample(&self, t: f64) -> RefSample {
        // A small tolerance so that t = k dt computed in floating point picks sample k.
        let k = ((t / self.dt) + 1e-6).floor().max(0.0) as usize;
        self.samples[k.min(self.samples.len() - 1)]
    }

    fn segments(&self) -> usize {
        self.samples.last().map_or(1, |s| s.segment + 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector4;

    #[test]
    fn sampled_reference_holds_and_validates() {
        let s = |x: f64| RefSample {
            q: Vector4::new(x, 0.5, 0.5, 0.0),
            ..Default::default()
        };
        let r = SampledReference::new(1e-3, vec![s(0.1), s(0.2), s(0.3)]).unwrap();
        assert!((r.duration() - 2e-3).abs() < 1e-15);
        assert_eq!(r.sample(1e-3).q.x, 0.2);
        assert_eq!(r.sample(1.5e-3).q.x, 0.2);
        assert_eq!(r.sample(10.0).q.x, 0.3);
        assert!(SampledReference::new(0.0, vec![s(0.1)]).is_err());
        assert!(SampledReference::new(1e-3, vec![]).is_err());
        let mut bad = s(0.1);
        bad.qd[2] = f64::NAN;
        assert!(matches!(
            SampledReference::new(1e-3, vec![s(0.1), bad]),
            Err(Error::NonFinite { ref field, .. }) if field == "qd_ref[1][2]"
        ));
    }

    #[test]
    fn segment_indices_are_bounded_and_ordered() {
        let seg = |i: usize| RefSample {
            segment: i,
            ..Default::default()
        };
        let ok = SampledReference::new(1e-3, vec![seg(0), seg(0), seg(2)]).unwrap();
        assert_eq!(ok.segments(), 3);
        for (samples, bad) in [
            (vec![seg(0), seg(3), seg(3)], "segment[1]"),
            (vec![seg(1), seg(0)], "segment[1]"),
            (vec![seg(0), seg(usize::MAX)], "segment[1]"),
            (vec![seg(1)], "segment[0]"),
        ] {
            assert!(matches!(
                SampledReference::new(1e-3, samples),
                Err(Error::InvalidArgument { ref field, .. }) if field == bad
            ));
        }
    }
}
