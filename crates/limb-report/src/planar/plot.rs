//! The results page's plots: Fig. 4 of the goal study, and the
//! population's outcomes against body mass and height.

use std::path::Path;

use limb_sim::evaluation::Outcome;
use limb_sim::study::TrialRecord;
use plotters::prelude::*;

use super::population::{STUDIES, reachable};
use super::records::ok;
use crate::ReportError;
use crate::plot::{draw_legend, drawn, register_font};

/// Draw the goal study's records: successes as circles, failures as crosses.
pub(super) fn plot_fig4(goals: &[&TrialRecord], path: &Path, title: &str) -> Result<(), ReportError> {
    register_font()?;
    drawn(path, || {
        let root = BitMapBackend::new(path, (800, 560)).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(55)
            .build_cartesian_2d(-0.7..0.9, 0.05..0.9)?;
        chart
            .configure_mesh()
            .x_desc("shank goal q_s (rad)")
            .y_desc("thigh goal q_t (rad)")
            .label_style(("sans-serif", 14))
            .draw()?;
        // Hyperextension: q_s - q_t > -0.01, to the right of q_s = q_t - 0.01.
        chart
            .draw_series(LineSeries::new([(0.05 - 0.01, 0.05), (0.9 - 0.01, 0.9)], RED.stroke_width(2)))?
            .label("hyperextension: q_s = q_t - 0.01")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], RED));
        let pts = |f: bool| {
            goals
                .iter()
                .filter(move |r| ok(r) == f)
                .map(|r| (r.trial.config.goal_rad[1], r.trial.config.goal_rad[0]))
                .collect::<Vec<_>>()
        };
        chart
            .draw_series(pts(true).into_iter().map(|p| Circle::new(p, 7, BLUE.stroke_width(2))))?
            .label("success")
            .legend(|(x, y)| Circle::new((x + 9, y), 5, BLUE.stroke_width(2)));
        chart
            .draw_series(pts(false).into_iter().map(|p| Cross::new(p, 7, RED.stroke_width(2))))?
            .label("failure")
            .legend(|(x, y)| Cross::new((x + 9, y), 5, RED.stroke_width(2)));
        for (name, g) in [("Goal 1", limb_sim::trial::GOAL_1), ("Goal 2", limb_sim::trial::GOAL_2)] {
            let (x, y) = (g[1], g[0]);
            chart.draw_series(std::iter::once(Rectangle::new(
                [(x - 0.04, y - 0.03), (x + 0.04, y + 0.03)],
                BLACK.stroke_width(1),
            )))?;
            chart.draw_series(std::iter::once(Text::new(name, (x + 0.05, y + 0.035), ("sans-serif", 14))))?;
        }
        draw_legend(&mut chart, SeriesLabelPosition::LowerRight)?;
        root.present()?;
        Ok(())
    })
}

/// An outcome's colour in the plot.
trait Colour {
    fn colour(self) -> RGBColor;
}

impl Colour for Outcome {
    fn colour(self) -> RGBColor {
        match self {
            Outcome::Reached => RGBColor(0, 110, 200),
            Outcome::Refused => RGBColor(120, 120, 120),
            Outcome::Short => RGBColor(230, 150, 0),
            Outcome::Harm => RGBColor(210, 30, 30),
            Outcome::Error => BLACK,
        }
    }
}

/// Outcome (rows, one per [`Outcome`]) against true body mass and height,
/// one panel each, a dot per trial (filled: reachable for the true body;
/// hollow: not), identification off above its row's centre, on below.
pub(super) fn plot_population(records: &[TrialRecord], path: &Path) -> Result<(), ReportError> {
    register_font()?;
    drawn(path, || {
        let root = BitMapBackend::new(path, (1100, 480)).into_drawing_area();
        root.fill(&WHITE)?;
        let panels = root.split_evenly((1, 2));
        let rows: Vec<(f64, f64, usize, bool, Outcome)> = records
            .iter()
            .filter_map(|r| {
                let s = STUDIES.iter().position(|s| *s == r.trial.study)?;
                let p = r.trial.person?;
                Some((p.body_mass_kg, p.height_m, s, reachable(r).unwrap_or(false), Outcome::of_record(r)))
            })
            .collect();
        let y_of = |o: Outcome| Outcome::ALL.iter().position(|x| *x == o).unwrap_or(0) as f64;
        for (k, panel) in panels.iter().enumerate() {
            let (name, range) =
                if k == 0 { ("true body mass (kg)", 40.0..135.0) } else { ("true height (m)", 1.42..1.98) };
            let mut chart = ChartBuilder::on(panel)
                .caption(format!("outcome against {name}"), ("sans-serif", 18))
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(150)
                .build_cartesian_2d(range, -0.5..(Outcome::ALL.len() as f64 - 0.5))?;
            chart
                .configure_mesh()
                .x_desc(name)
                .y_labels(Outcome::ALL.len())
                .y_label_formatter(&|y| {
                    let i = y.round();
                    if (y - i).abs() < 1e-6 && i >= 0.0 {
                        Outcome::ALL.get(i as usize).map_or(String::new(), |o| o.label().to_string())
                    } else {
                        String::new()
                    }
                })
                .label_style(("sans-serif", 13))
                .draw()?;
            for &(m, h, s, reach, o) in &rows {
                let x = if k == 0 { m } else { h };
                // Deterministic jitter from the value, so the plot does not change between runs.
                let j = ((x * 7919.0).fract() - 0.5) * 0.25;
                let y = y_of(o) + if s == 0 { 0.18 } else { -0.18 } + j * 0.5;
                let style = if reach { o.colour().filled() } else { o.colour().stroke_width(1) };
                chart.draw_series(std::iter::once(Circle::new((x, y), 3, style)))?;
            }
        }
        root.present()?;
        Ok(())
    })
}
