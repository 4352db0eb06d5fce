//! What a person sees of one closed-loop run: a figure and a one-screen summary.

use crate::plot::{self, Row, Series};
use anyhow::Result;
use fmi_master::Recording;
use robotarm::closed_loop::Trace;
use robotarm::metrics::RunMetrics;
use std::fmt::Write;
use std::path::Path;

/// Desired vs actual position, error and torque per joint.
pub fn figure(path: &Path, title: &str, trace: &Trace) -> Result<()> {
    let time: Vec<f64> = trace.samples.iter().map(|s| s.t).collect();
    let pick = |f: &dyn Fn(&robotarm::closed_loop::Sample, usize) -> f64, label: &str| {
        std::array::from_fn(|i| Series {
            label: label.to_string(),
            values: trace.samples.iter().map(|s| f(s, i)).collect(),
        })
    };
    let [qd1, qd2, qd3] = pick(&|s, i| s.qd[i], "desired q_d");
    let [q1, q2, q3] = pick(&|s, i| s.q[i], "actual q");
    let [e1, e2, e3] = pick(&|s, i| s.e[i], "e = q_d - q");
    let [t1, t2, t3] = pick(&|s, i| s.tau[i], "tau");
    let rows = [
        Row {
            quantity: "position [rad]".into(),
            joints: [vec![qd1, q1], vec![qd2, q2], vec![qd3, q3]],
        },
        Row {
            quantity: "tracking error [rad]".into(),
            joints: [vec![e1], vec![e2], vec![e3]],
        },
        Row {
            quantity: "control torque [N m]".into(),
            joints: [vec![t1], vec![t2], vec![t3]],
        },
    ];
    plot::joint_figure(path, title, &time, &rows)
}

/// A one-screen summary of the metrics.
pub fn summary(title: &str, rec: &Recording, m: &RunMetrics) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{title}");
    let _ = writeln!(
        s,
        "{} communication points, t = {} .. {} s; window for RMS/max/TV/HF: t >= {} s",
        rec.len(),
        rec.time.first().copied().unwrap_or(0.0),
        rec.time.last().copied().unwrap_or(0.0),
        m.settings.window_start
    );
    let _ = writeln!(
        s,
        "{:<28}{:>14}{:>14}{:>14}",
        "metric", "joint 1", "joint 2", "joint 3"
    );
    let row = |s: &mut String, name: &str, f: &dyn Fn(usize) -> String| {
        let _ = writeln!(s, "{:<28}{:>14}{:>14}{:>14}", name, f(0), f(1), f(2));
    };
    let j = &m.joints;
    row(&mut s, "RMS e [rad]", &|i| format!("{:.3e}", j[i].rms_e));
    row(&mut s, "max |e| [rad]", &|i| {
        format!("{:.3e}", j[i].max_abs_e)
    });
    row(&mut s, "IAE [rad s]", &|i| format!("{:.3e}", j[i].iae));
    row(&mut s, "ISE [rad^2 s]", &|i| format!("{:.3e}", j[i].ise));
    row(&mut s, "RMS tau [N m]", &|i| format!("{:.3}", j[i].rms_tau));
    row(&mut s, "TV tau [N m/s]", &|i| format!("{:.1}", j[i].tv_tau));
    row(&mut s, "HF tau > 10 Hz [N m]", &|i| {
        format!("{:.3e}", j[i].hf_tau)
    });
    row(&mut s, "r sign flips [1/s]", &|i| {
        format!("{:.1}", j[i].r_flips)
    });
    row(&mut s, "R(f, fhat)", &|i| {
        j[i].corr_f_fhat.map_or("-".into(), |r| format!("{r:.3}"))
    });
    s
}
