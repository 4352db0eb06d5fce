//! E2: the three controllers under the large disturbance, overlaid per joint (Figs. 21-29).

use super::e1::{self, CONTROLLERS, rms_e};
use super::report::{self, Claim, Outcome, joints3, per_joint};
use super::{Context, FmuRun};
use crate::scenario::Disturbance;
use anyhow::Result;

pub fn run(ctx: &Context) -> Result<Outcome> {
    let dir = ctx.dir("e2")?;
    let runs = e1::compare(ctx, &dir, Disturbance::Large)?;
    let [fz, pl, im] = &runs;
    let mut claims = vec![e1::smallest_error_claim(
        "E2.a",
        "large disturbance: \"the improved method has the smallest error\"",
        &runs,
    )];
    let max_e = |r: &FmuRun| per_joint(&r.metrics, |j| j.max_abs_e);
    let im_max = (0..3)
        .filter(|&i| max_e(im)[i] < max_e(fz)[i] && max_e(im)[i] < max_e(pl)[i])
        .count();
    claims.push(Claim {
        id: "E2.b".into(),
        paper: "large disturbance: smallest error (peak error)".into(),
        ours: format!(
            "max abs e (t >= 5 s) [rad]: fuzzy {}; plain {}; improved {}",
            joints3(max_e(fz)),
            joints3(max_e(pl)),
            joints3(max_e(im))
        ),
        test: format!("improved max abs e < both others on all 3 joints (holds on {im_max})"),
        holds: im_max == 3,
    });
    // "strong robustness": how much each controller's error grows from the general to the large
    // disturbance (the general runs again, not written: E1 has their files)
    let mut ratio = Vec::new();
    for ((kind, key, label), large) in CONTROLLERS.iter().zip(&runs) {
        let general = ctx.run(
            None,
            key,
            label,
            &ctx.scenario(*kind, Disturbance::General, Vec::new()),
        )?;
        let (g, l) = (rms_e(&general), rms_e(large));
        ratio.push([l[0] / g[0], l[1] / g[1], l[2] / g[2]]);
    }
    let im_ratio = (0..3)
        .filter(|&i| ratio[2][i] < ratio[0][i] && ratio[2][i] < ratio[1][i])
        .count();
    claims.push(Claim {
        id: "E2.c".into(),
        paper: "the improved method has \"strong robustness\" under the large disturbance".into(),
        ours: format!(
            "RMS e large / RMS e general, joints 1/2/3: fuzzy {}; plain {}; improved {}",
            joints3(ratio[0]),
            joints3(ratio[1]),
            joints3(ratio[2])
        ),
        test: format!(
            "improved's error grows least (smallest ratio) on all 3 joints (holds on {im_ratio})"
        ),
        holds: im_ratio == 3,
    });
    let refs: Vec<&FmuRun> = runs.iter().collect();
    let mut text = report::header(
        ctx,
        "E2",
        "three controllers under the large disturbance",
        &format!(
            "As E1 but with the large disturbance alpha = (37, 118, 118), beta = 1 (tau_d up to \
             118 N m on joints 2 and 3). Same controllers and gains as E1 (no retuning): {} s at \
             h = 1 ms through the FMUs with fmi-master. For the robustness ratio the three general \
             runs are repeated (not written; E1 has them).",
            ctx.duration()
        ),
    );
    text.push_str("## Claims\n\n");
    text.push_str(&report::claims_markdown(&claims));
    text.push_str("\n## Metrics under the large disturbance\n\n");
    text.push_str(&report::metrics_markdown(&refs));
    text.push_str(
        "\n## Files\n\n- `fuzzy.csv`, `rbf_plain.csv`, `rbf_improved.csv`: the master's CSV of each \
         run\n- `metrics.json`, `metrics.csv`\n- `comparison.svg` (position/error/torque per joint, \
         the three overlaid: Figs. 21-29), `comparison_after_5s.svg`\n",
    );
    let report = report::write_report(&dir, &text)?;
    Ok(Outcome {
        id: "E2",
        title: "three controllers, large disturbance".into(),
        report,
        claims,
        headline: vec![e1::headline(&runs)],
        wall_seconds: 0.0,
    })
}
