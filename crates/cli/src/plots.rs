//! PNG figures (plotters, bitmap backend, a bundled DejaVu Sans so no system fonts are needed).
use anyhow::{anyhow, Result};
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

static FONT: Once = Once::new();

pub(crate) fn font() {
    FONT.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../assets/DejaVuSans.ttf");
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, bytes);
    });
}

pub(crate) fn err(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow!("plotting failed: {e}")
}

const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// Named `(x, y)` series on one set of axes.
pub type Series<'a> = (&'a str, Vec<(f64, f64)>);

fn panel(
    area: &DrawingArea<BitMapBackend, plotters::coord::Shift>,
    title: &str,
    xl: &str,
    yl: &str,
    series: &[Series],
    log_y: bool,
) -> Result<()> {
    let xs = series.iter().flat_map(|s| s.1.iter().map(|p| p.0));
    let ys: Vec<f64> = series
        .iter()
        .flat_map(|s| s.1.iter().map(|p| p.1))
        .filter(|v| v.is_finite())
        .collect();
    let (x0, x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    let (mut y0, mut y1) = ys
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &y| {
            (a.min(y), b.max(y))
        });
    if !(x0.is_finite() && y0.is_finite()) {
        return Ok(());
    }
    if log_y {
        y0 = y0.max(1e-6);
    }
    if y1 <= y0 {
        y1 = y0 + 1.0;
    }
    let x1 = if x1 > x0 { x1 } else { x0 + 1.0 };
    let mut b = ChartBuilder::on(area);
    b.caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60);
    macro_rules! draw {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(xl)
                .y_desc(yl)
                .label_style(("sans-serif", 14))
                .draw()
                .map_err(err)?;
            for (k, (name, pts)) in series.iter().enumerate() {
                let c = COLOURS[k % COLOURS.len()];
                chart
                    .draw_series(LineSeries::new(
                        pts.iter().copied().filter(|p| p.1.is_finite()),
                        c.stroke_width(2),
                    ))
                    .map_err(err)?
                    .label(*name)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                    });
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font(("sans-serif", 14))
                .draw()
                .map_err(err)?;
        }};
    }
    if log_y {
        draw!(b
            .build_cartesian_2d(x0..x1, (y0..y1 * 1.1).log_scale())
            .map_err(err)?);
    } else {
        draw!(b
            .build_cartesian_2d(x0..x1, y0..y1 + (y1 - y0) * 0.05)
            .map_err(err)?);
    }
    Ok(())
}

/// Side-by-side panels, each `(title, x label, y label, series, log y)`.
pub fn line_panels(path: &Path, panels: &[(&str, &str, &str, Vec<Series>, bool)]) -> Result<()> {
    font();
    let root = BitMapBackend::new(path, (600 * panels.len() as u32, 450)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    for (area, (t, xl, yl, s, log)) in root.split_evenly((1, panels.len())).iter().zip(panels) {
        panel(area, t, xl, yl, s, *log)?;
    }
    root.present().map_err(err)
}

/// Grouped bars: one group per label, one bar per series, values in [0, 1].
pub fn grouped_bars(
    path: &Path,
    title: &str,
    y_label: &str,
    labels: &[String],
    series: &[(&str, Vec<f64>)],
) -> Result<()> {
    font();
    let root = BitMapBackend::new(path, (1100, 500)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let n = labels.len().max(1);
    let k = series.len().max(1) as f64;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(50)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..n as f64, 0.0..1.05)
        .map_err(err)?;
    let names = labels.to_vec();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(n + 1)
        .x_label_formatter(&|x| names.get(x.floor() as usize).cloned().unwrap_or_default())
        .y_desc(y_label)
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(err)?;
    for (s, (name, vals)) in series.iter().enumerate() {
        let c = COLOURS[s % COLOURS.len()];
        let w = 0.8 / k;
        chart
            .draw_series(vals.iter().enumerate().map(|(i, &v)| {
                let x0 = i as f64 + 0.1 + s as f64 * w;
                Rectangle::new([(x0, 0.0), (x0 + w * 0.9, v.clamp(0.0, 1.05))], c.filled())
            }))
            .map_err(err)?
            .label(*name)
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], c.filled()));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(err)?;
    root.present().map_err(err)
}

/// Overlaid histograms of values in [0, 1] (20 bins), as fractions of each series.
pub fn histograms(path: &Path, title: &str, series: &[(&str, Vec<f32>)]) -> Result<()> {
    let bins = 20;
    let lines: Vec<Series> = series
        .iter()
        .map(|(name, v)| {
            let mut h = vec![0usize; bins];
            for &x in v {
                h[((x.clamp(0.0, 1.0) * bins as f32) as usize).min(bins - 1)] += 1;
            }
            let total = v.len().max(1) as f64;
            let pts = h
                .iter()
                .enumerate()
                .map(|(i, &c)| ((i as f64 + 0.5) / bins as f64, c as f64 / total))
                .collect();
            (*name, pts)
        })
        .collect();
    line_panels(
        path,
        &[(
            title,
            "score (grasp probability)",
            "fraction of pairs",
            lines,
            false,
        )],
    )
}

/// A grid of coloured cells: one row per `(label, colours)`, columns are ranks 1..=`columns`
/// (missing cells stay white). The caller's title says what the colours mean.
pub fn outcome_grid(
    path: &Path,
    title: &str,
    rows: &[(String, Vec<RGBColor>)],
    columns: usize,
) -> Result<()> {
    font();
    let height = 110 + 34 * rows.len() as u32;
    let root = BitMapBackend::new(path, (1000, height)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 17))
        .margin(12)
        .x_label_area_size(30)
        .y_label_area_size(230)
        .build_cartesian_2d(0.5f64..columns as f64 + 0.5, 0f64..rows.len() as f64)
        .map_err(err)?;
    let names: Vec<&str> = rows.iter().map(|r| r.0.as_str()).collect();
    let n = rows.len();
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(columns)
        .x_label_formatter(&|x| format!("{x:.0}"))
        .x_desc("rank")
        .y_labels(2 * n + 1)
        .y_label_formatter(&|y| {
            // Label each row at its middle.
            let k = (y - 0.5).round();
            if (y - 0.5 - k).abs() > 1e-6 || k < 0.0 {
                return String::new();
            }
            names
                .get(n.saturating_sub(k as usize + 1))
                .map_or(String::new(), |s| s.to_string())
        })
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(err)?;
    for (i, (_, cells)) in rows.iter().enumerate() {
        let y = (n - 1 - i) as f64;
        chart
            .draw_series(cells.iter().take(columns).enumerate().map(|(k, c)| {
                let x = k as f64 + 1.0;
                Rectangle::new([(x - 0.45, y + 0.1), (x + 0.45, y + 0.9)], c.filled())
            }))
            .map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}
