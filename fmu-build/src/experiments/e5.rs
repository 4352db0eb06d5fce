//! E5: chattering. RbfSmc with the sgn robust term against the boundary layer (sat, phi = 0.05),
//! and FuzzySmc with Phi_d = 50 against Phi_d = Kf (its default), under the general disturbance.

use super::report::{self, Claim, Group, Outcome, Quantity, joints3, num, per_joint};
use super::{Context, FmuRun};
use crate::scenario::{ControllerKind, Disturbance};
use anyhow::Result;

fn p(k: &str, v: &str) -> (String, String) {
    (k.to_string(), v.to_string())
}

pub fn run(ctx: &Context) -> Result<Outcome> {
    let dir = ctx.dir("e5")?;
    let phi50: Vec<(String, String)> = (1..=3)
        .map(|i| p(&format!("FuzzySmc.Phi_d[{i}]"), "50"))
        .collect();
    let cases = [
        (
            ControllerKind::Rbf,
            "rbf_sign",
            "improved RBF-NN SMC, sgn",
            vec![p("RbfSmc.robust", "sign")],
        ),
        (
            ControllerKind::Rbf,
            "rbf_sat",
            "improved RBF-NN SMC, sat (phi = 0.05)",
            vec![p("RbfSmc.robust", "sat"), p("RbfSmc.phi", "0.05")],
        ),
        (
            ControllerKind::Fuzzy,
            "fuzzy_phid_kf",
            "fuzzy SMC, Phi_d = Kf (default)",
            Vec::new(),
        ),
        (
            ControllerKind::Fuzzy,
            "fuzzy_phid_50",
            "fuzzy SMC, Phi_d = 50",
            phi50,
        ),
    ];
    let mut runs = Vec::new();
    for (kind, key, label, params) in cases {
        let s = ctx.scenario(kind, Disturbance::General, params);
        runs.push(ctx.run(Some(&dir), key, label, &s)?);
    }
    let refs: Vec<&FmuRun> = runs.iter().collect();
    report::write_metrics(&dir, &refs)?;
    let (sgn, sat, fkf, f50) = (&runs[0], &runs[1], &runs[2], &runs[3]);

    let duration = ctx.duration();
    let zoom = if duration >= 11.0 {
        (10.0, 11.0)
    } else {
        (duration - 1.0, duration)
    };
    fn group<'a>(label: &str, quantity: Quantity, runs: Vec<&'a FmuRun>) -> Group<'a> {
        Group {
            label: label.to_string(),
            quantity,
            runs,
        }
    }
    report::grouped_figure(
        &dir.join("torque_zoom.svg"),
        &format!(
            "Chattering, general disturbance, zoom on {} s <= t <= {} s (every sample drawn)",
            zoom.0, zoom.1
        ),
        &[
            group("RbfSmc torque [N m]", Quantity::Torque, vec![sgn, sat]),
            group("FuzzySmc torque [N m]", Quantity::Torque, vec![f50, fkf]),
            group(
                "RbfSmc sliding variable r [rad/s]",
                Quantity::Sliding,
                vec![sgn, sat],
            ),
            group(
                "FuzzySmc sliding variable r [rad/s]",
                Quantity::Sliding,
                vec![f50, fkf],
            ),
        ],
        Some(zoom),
    )?;
    // period-2 chatter fills a 1 s window solid: 50 ms shows every switch
    let fine = (zoom.0, zoom.0 + 0.05);
    report::grouped_figure(
        &dir.join("torque_zoom_50ms.svg"),
        &format!(
            "Chattering, general disturbance, zoom on {} s <= t <= {} s",
            fine.0, fine.1
        ),
        &[
            group("RbfSmc torque [N m]", Quantity::Torque, vec![sgn, sat]),
            group("FuzzySmc torque [N m]", Quantity::Torque, vec![f50, fkf]),
        ],
        Some(fine),
    )?;
    report::grouped_figure(
        &dir.join("overview.svg"),
        &format!("Chattering cases, general disturbance, whole run ({duration} s)"),
        &[
            group("RbfSmc torque [N m]", Quantity::Torque, vec![sgn, sat]),
            group("FuzzySmc torque [N m]", Quantity::Torque, vec![f50, fkf]),
            group("tracking error e [rad]", Quantity::Error, refs.clone()),
        ],
        None,
    )?;

    let tv = |r: &FmuRun| per_joint(&r.metrics, |j| j.tv_tau);
    let hf = |r: &FmuRun| per_joint(&r.metrics, |j| j.hf_tau);
    let flips = |r: &FmuRun| per_joint(&r.metrics, |j| j.r_flips);
    let rms = |r: &FmuRun| per_joint(&r.metrics, |j| j.rms_e);
    let count = |f: &dyn Fn(usize) -> bool| (0..3).filter(|&i| f(i)).count();

    let order = count(&|i| tv(f50)[i] > 10.0 * tv(fkf)[i] && hf(f50)[i] > 10.0 * hf(fkf)[i]);
    let vs50 = count(&|i| tv(sgn)[i] < tv(f50)[i] && hf(sgn)[i] < hf(f50)[i]);
    let vskf = count(&|i| tv(sgn)[i] < tv(fkf)[i] && hf(sgn)[i] < hf(fkf)[i]);
    let satbetter = count(&|i| tv(sat)[i] < tv(sgn)[i] && hf(sat)[i] < hf(sgn)[i]);
    let claims = vec![
        Claim {
            id: "E5.a".into(),
            paper: "FSMC: \"chattering interference is very obvious\" (the paper's FSMC; here Phi_d = 50)".into(),
            ours: format!(
                "TV [N m/s] Phi_d = 50: {} vs Phi_d = Kf: {}; HF [N m]: {} vs {}; r flips [1/s]: {} vs {}",
                joints3(tv(f50)),
                joints3(tv(fkf)),
                joints3(hf(f50)),
                joints3(hf(fkf)),
                joints3(flips(f50)),
                joints3(flips(fkf))
            ),
            test: format!(
                "Phi_d = 50 has > 10x the TV and HF of Phi_d = Kf on all 3 joints (holds on {order})"
            ),
            holds: order == 3,
        },
        Claim {
            id: "E5.b".into(),
            paper: "the improved method \"reduces the chattering effectively\" (vs the chattering FSMC, Phi_d = 50)".into(),
            ours: format!(
                "TV improved (sgn) {} vs FSMC Phi_d = 50 {}; HF {} vs {}",
                joints3(tv(sgn)),
                joints3(tv(f50)),
                joints3(hf(sgn)),
                joints3(hf(f50))
            ),
            test: format!("improved TV and HF < FSMC's on all 3 joints (holds on {vs50})"),
            holds: vs50 == 3,
        },
        Claim {
            id: "E5.c".into(),
            paper: "the same claim against the smooth FSMC (Phi_d = Kf, the unit's default)".into(),
            ours: format!(
                "TV improved (sgn) {} vs FSMC Phi_d = Kf {}; HF {} vs {}",
                joints3(tv(sgn)),
                joints3(tv(fkf)),
                joints3(hf(sgn)),
                joints3(hf(fkf))
            ),
            test: format!("improved TV and HF < FSMC's on all 3 joints (holds on {vskf})"),
            holds: vskf == 3,
        },
        Claim {
            id: "E5.d".into(),
            paper: "(not the paper's: docs/MODEL.md 2a) the boundary layer sat(r / 0.05) removes the sgn term's chattering".into(),
            ours: format!(
                "TV sat {} vs sgn {}; HF sat {} vs sgn {}; RMS e sat {} vs sgn {}",
                joints3(tv(sat)),
                joints3(tv(sgn)),
                joints3(hf(sat)),
                joints3(hf(sgn)),
                joints3(rms(sat)),
                joints3(rms(sgn))
            ),
            test: format!("sat TV and HF < sgn's on all 3 joints (holds on {satbetter})"),
            holds: satbetter == 3,
        },
    ];

    let mut text = report::header(
        ctx,
        "E5",
        "chattering: sgn vs boundary layer, FSMC Phi_d = 50 vs Phi_d = Kf",
        &format!(
            "General disturbance, {duration} s at h = 1 ms through the FMUs with fmi-master. \
             RbfSmc at its defaults (shipped PSO set, Gamma = 100) with `robust = sign` and with \
             `robust = sat`, `phi = 0.05`; FuzzySmc at its defaults (Phi_d = Kf = (150, 250, 180)) \
             and with `Phi_d[1..3] = 50`. Chattering indices on t >= 5 s: TV = total variation \
             of tau per second, HF = RMS of tau above 10 Hz, r sign flips per second."
        ),
    );
    text.push_str("## Claims\n\n");
    text.push_str(&report::claims_markdown(&claims));
    text.push_str("\n## Metrics\n\n");
    text.push_str(&report::metrics_markdown(&refs));
    text.push_str(&format!(
        "\n## Files\n\n- `rbf_sign.csv`, `rbf_sat.csv`, `fuzzy_phid_kf.csv`, `fuzzy_phid_50.csv`: \
         the master's CSV of each run\n- `metrics.json`, `metrics.csv`\n- `torque_zoom.svg`: tau \
         and r per joint on {} s <= t <= {} s, sgn vs sat and Phi_d = Kf vs 50; `overview.svg`: the \
         whole run; `torque_zoom_50ms.svg`: tau on the first 50 ms of the zoom, \
         where each switch of the period-2 chatter shows\n",
        zoom.0, zoom.1
    ));
    let report = report::write_report(&dir, &text)?;
    let mean = |v: [f64; 3]| (v[0] + v[1] + v[2]) / 3.0;
    Ok(Outcome {
        id: "E5",
        title: "chattering".into(),
        report,
        claims,
        headline: vec![format!(
            "joint-mean TV [N m/s]: RBF sgn {}, RBF sat {}, FSMC Phi_d = Kf {}, FSMC Phi_d = 50 {}; joint-mean HF [N m]: {}, {}, {}, {}",
            num(mean(tv(sgn))),
            num(mean(tv(sat))),
            num(mean(tv(fkf))),
            num(mean(tv(f50))),
            num(mean(hf(sgn))),
            num(mean(hf(sat))),
            num(mean(hf(fkf))),
            num(mean(hf(f50)))
        )],
        wall_seconds: 0.0,
    })
}
