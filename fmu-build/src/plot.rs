//! SVG figures a person reads at a glance: one panel per joint and quantity, and plain line
//! charts (PSO history, Table 1).

use anyhow::{Result, anyhow};
use plotters::prelude::*;
use std::path::Path;

/// One curve of a panel.
pub struct Series {
    pub label: String,
    pub values: Vec<f64>,
}

/// A row of the figure: one quantity, one panel per joint.
pub struct Row {
    /// e.g. "position [rad]".
    pub quantity: String,
    pub joints: [Vec<Series>; 3],
}

const COLORS: [RGBColor; 6] = [
    RGBColor(0, 0, 0),
    RGBColor(214, 39, 40),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
];

/// Points kept per curve: a min/max envelope per bucket, so chattering stays visible.
const BUCKETS: usize = 1500;

fn envelope(time: &[f64], values: &[f64]) -> Vec<(f64, f64)> {
    let n = time.len().min(values.len());
    if n <= 2 * BUCKETS {
        return time
            .iter()
            .copied()
            .zip(values.iter().copied())
            .take(n)
            .collect();
    }
    let mut points = Vec::with_capacity(2 * BUCKETS);
    for b in 0..BUCKETS {
        let (lo, hi) = (
            b * n / BUCKETS,
            ((b + 1) * n / BUCKETS).max(b * n / BUCKETS + 1),
        );
        let bucket = &values[lo..hi];
        let (imin, imax) = bucket.iter().enumerate().fold((0, 0), |(a, z), (i, v)| {
            (
                if *v < bucket[a] { i } else { a },
                if *v > bucket[z] { i } else { z },
            )
        });
        for i in if imin <= imax {
            [imin, imax]
        } else {
            [imax, imin]
        } {
            points.push((time[lo + i], bucket[i]));
        }
    }
    points
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9);
    (lo - pad, hi + pad)
}

/// Writes a grid of panels: one row per quantity, one column per joint.
pub fn joint_figure(path: &Path, title: &str, time: &[f64], rows: &[Row]) -> Result<()> {
    let err = |e: DrawingAreaErrorKind<std::io::Error>| anyhow!("plot {}: {e}", path.display());
    let height = 60 + 300 * rows.len() as u32;
    let root = SVGBackend::new(path, (1500, height)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(title, ("sans-serif", 24)).map_err(err)?;
    let panels = root.split_evenly((rows.len(), 3));
    let (t0, t1) = (
        time.first().copied().unwrap_or(0.0),
        time.last().copied().unwrap_or(1.0),
    );
    for (k, area) in panels.iter().enumerate() {
        let (row, joint) = (&rows[k / 3], k % 3);
        let curves = &row.joints[joint];
        let (lo, hi) = range(curves.iter().flat_map(|s| s.values.iter().copied()));
        let mut chart = ChartBuilder::on(area)
            .caption(
                format!("joint {}: {}", joint + 1, row.quantity),
                ("sans-serif", 16),
            )
            .margin(8)
            .x_label_area_size(28)
            .y_label_area_size(60)
            .build_cartesian_2d(t0..t1, lo..hi)
            .map_err(err)?;
        chart.configure_mesh().x_desc("t [s]").draw().map_err(err)?;
        for (i, series) in curves.iter().enumerate() {
            let color = COLORS[i % COLORS.len()];
            chart
                .draw_series(LineSeries::new(envelope(time, &series.values), &color))
                .map_err(err)?
                .label(series.label.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// Writes one chart of (x, y) curves.
pub fn line_chart(
    path: &Path,
    title: &str,
    axes: (&str, &str),
    curves: &[(String, Vec<(f64, f64)>)],
) -> Result<()> {
    let err = |e: DrawingAreaErrorKind<std::io::Error>| anyhow!("plot {}: {e}", path.display());
    let root = SVGBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (x0, x1) = range(curves.iter().flat_map(|(_, p)| p.iter().map(|q| q.0)));
    let (y0, y1) = range(curves.iter().flat_map(|(_, p)| p.iter().map(|q| q.1)));
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(axes.0)
        .y_desc(axes.1)
        .draw()
        .map_err(err)?;
    for (i, (label, points)) in curves.iter().enumerate() {
        let color = COLORS[i % COLORS.len()];
        chart
            .draw_series(LineSeries::new(points.iter().copied(), &color))
            .map_err(err)?
            .label(label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn envelope_keeps_the_extremes_of_every_bucket() {
        let time: Vec<f64> = (0..100_000).map(|i| i as f64).collect();
        // A period-2 chatter between -1 and 1 must survive decimation as the full band.
        let values: Vec<f64> = (0..100_000)
            .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let points = envelope(&time, &values);
        assert!(points.len() <= 2 * BUCKETS);
        assert!(points.iter().filter(|p| p.1 == 1.0).count() >= BUCKETS - 1);
        assert!(points.iter().filter(|p| p.1 == -1.0).count() >= BUCKETS - 1);
        assert!(
            points.windows(2).all(|w| w[0].0 <= w[1].0),
            "time stays ordered"
        );
    }
}
