//! The run summary as a text table: per segment and overall tracking
//! errors, tensions and slack, then the slack intervals and where the run
//! stopped. `Display` of [`Summary`] gives it with segments numbered;
//! [`Summary::report`] with segments named by their waypoints.
//!
//! ```
//! use cspr_core::{simulate, CascadePd, ControllerConfig, Robot, Scenario, SimOptions};
//! let robot = Robot::paper();
//! let plan = Scenario::paper().plan(&robot).unwrap();
//! let c = CascadePd::new(&robot, &ControllerConfig::default()).unwrap();
//! let run = simulate(&robot, &plan, &c, &SimOptions::default(), None).unwrap();
//! let table = run.summary.to_string();
//! assert!(table.starts_with("Tracking summary"));
//! assert_eq!(table.lines().filter(|l| l.contains("overall")).count(), 1);
//! ```

use std::fmt::{self, Write};

use crate::sim::{SegmentSummary, Summary};

/// `v * scale` with `decimals` decimals, or `-` when there is no value.
fn cell(v: Option<f64>, scale: f64, decimals: usize) -> String {
    v.map_or_else(|| "-".into(), |v| format!("{:.*}", decimals, v * scale))
}

fn row(out: &mut String, label: &str, s: &SegmentSummary) -> fmt::Result {
    writeln!(
        out,
        "  {:<14} {:>7.3} {:>8} {:>8} {:>8} {:>8} {:>7} {:>8} {:>8} {:>8.3} {:>11}",
        label,
        s.duration,
        cell(Some(s.max_error_x), 1e3, 3),
        cell(Some(s.max_error_y), 1e3, 3),
        cell(Some(s.max_error_z), 1e3, 3),
        cell(Some(s.max_error_delta), 180.0 / std::f64::consts::PI, 3),
        cell(Some(s.max_error_3d), 1e3, 3),
        cell(s.min_tension, 1.0, 3),
        cell(s.max_tension, 1.0, 3),
        s.slack_time,
        cell(s.min_ref_accel_z, 1.0, 3),
    )
}

impl Summary {
    /// The table, segment `k` labelled `k: names[k] -> names[k + 1]` when
    /// `names` (the waypoint names, one more than the segments) has them,
    /// else `k`. Errors in mm and degrees, tensions in N, times in s.
    pub fn report(&self, names: Option<&[String]>) -> String {
        let mut out = String::new();
        self.write_report(&mut out, names)
            .expect("writing to a String does not fail");
        out
    }

    fn write_report(&self, out: &mut String, names: Option<&[String]>) -> fmt::Result {
        writeln!(
            out,
            "Tracking summary (errors Q - Q* at the control instants)"
        )?;
        writeln!(
            out,
            "  {:<14} {:>7} {:>8} {:>8} {:>8} {:>8} {:>7} {:>8} {:>8} {:>8} {:>11}",
            "segment",
            "T [s]",
            "|ex| mm",
            "|ey| mm",
            "|ez| mm",
            "|ed| deg",
            "3D mm",
            "Tmin N",
            "Tmax N",
            "slack s",
            "min z* m/s2"
        )?;
        for (k, s) in self.segments.iter().enumerate() {
            let label = match names {
                Some(n) if n.len() > k + 1 => format!("{k}: {} -> {}", n[k], n[k + 1]),
                _ => k.to_string(),
            };
            row(out, &label, s)?;
        }
        row(out, "overall", &self.overall)?;
        let slack = &self.overall.slack_intervals;
        if slack.is_empty() {
            writeln!(
                out,
                "No slack: every pair tension stayed above the threshold."
            )?;
        } else {
            writeln!(
                out,
                "Slack intervals (tension <= {} N): {}, {:.4} s with a pair slack",
                self.slack_threshold,
                slack.len(),
                self.overall.slack_time
            )?;
            writeln!(
                out,
                "  {:>4} {:>10} {:>10} {:>10} segment",
                "pair", "start [s]", "end [s]", "min T [N]"
            )?;
            for iv in slack {
                writeln!(
                    out,
                    "  {:>4} {:>10.4} {:>10.4} {:>10.4} {}",
                    iv.pair + 1,
                    iv.start,
                    iv.end,
                    iv.min_tension,
                    iv.segment
                )?;
            }
        }
        if let Some(s) = &self.stopped {
            writeln!(
                out,
                "Stopped on slack at t = {:.4} s: pair {}, T = {:.4} N, segment {}",
                s.time,
                s.pair + 1,
                s.tension,
                s.segment
            )?;
        }
        Ok(())
    }
}

impl fmt::Display for Summary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.report(None))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{SlackInterval, SlackStop};

    fn segment(slack: Vec<SlackInterval>) -> SegmentSummary {
        SegmentSummary {
            steps: 10,
            duration: 0.01,
            max_error_x: 1e-3,
            max_error_y: 2e-3,
            max_error_z: 3e-3,
            max_error_delta: std::f64::consts::PI / 180.0,
            max_error_3d: 4e-3,
            min_tension: Some(0.5),
            max_tension: Some(9.0),
            slack_time: 0.002,
            min_ref_accel_z: None,
            slack_intervals: slack,
        }
    }

    #[test]
    fn table_has_a_row_per_segment_and_the_slack_and_stop_lines() {
        let iv = SlackInterval {
            pair: 2,
            start: 0.5,
            end: 0.625,
            min_tension: -0.25,
            segment: 1,
        };
        let s = Summary {
            overall: segment(vec![iv]),
            segments: vec![segment(vec![]), segment(vec![iv])],
            stopped: Some(SlackStop {
                time: 0.5,
                pair: 2,
                tension: -0.25,
                segment: 1,
            }),
            dt: 1e-3,
            substeps: 1,
            slack_threshold: 0.5,
        };
        let names = ["Q0".to_string(), "1a".into(), "1b".into()];
        let text = s.report(Some(&names));
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 2 + 3 + 2 + 1 + 1, "{text}");
        // Units: mm and degrees; a missing value is "-".
        assert_eq!(
            lines[2].split_whitespace().collect::<Vec<_>>(),
            [
                "0:", "Q0", "->", "1a", "0.010", "1.000", "2.000", "3.000", "1.000", "4.000",
                "0.500", "9.000", "0.002", "-"
            ]
        );
        assert!(lines[3].trim_start().starts_with("1: 1a -> 1b"));
        assert!(lines[5].starts_with("Slack intervals (tension <= 0.5 N): 1, 0.0020 s"));
        assert_eq!(
            lines[7].split_whitespace().collect::<Vec<_>>(),
            ["3", "0.5000", "0.6250", "-0.2500", "1"]
        );
        assert_eq!(
            lines[8],
            "Stopped on slack at t = 0.5000 s: pair 3, T = -0.2500 N, segment 1"
        );
        // Display numbers the segments.
        assert!(s
            .to_string()
            .lines()
            .nth(2)
            .unwrap()
            .trim_start()
            .starts_with("0 "));
    }
}
