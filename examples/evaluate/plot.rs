//! Fig. 4 of the goal study as a PNG.

use std::path::Path;

use limb::sim::study::TrialRecord;
use plotters::prelude::*;

use crate::records::ok;

/// Draw the goal study's records: successes as circles, failures as crosses.
pub fn plot_fig4(goals: &[&TrialRecord], path: &Path, title: &str) -> Result<(), Box<dyn std::error::Error>> {
    limb_cli::register_font()?;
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
    for (name, g) in [("Goal 1", limb::sim::trial::GOAL_1), ("Goal 2", limb::sim::trial::GOAL_2)] {
        let (x, y) = (g[1], g[0]);
        chart.draw_series(std::iter::once(Rectangle::new(
            [(x - 0.04, y - 0.03), (x + 0.04, y + 0.03)],
            BLACK.stroke_width(1),
        )))?;
        chart.draw_series(std::iter::once(Text::new(name, (x + 0.05, y + 0.035), ("sans-serif", 14))))?;
    }
    limb_cli::draw_legend(&mut chart, SeriesLabelPosition::LowerRight)?;
    root.present()?;
    Ok(())
}
