//! The 3D goal grid's plot.

use std::path::Path;

use plotters::prelude::*;

use limb_sim3d::study::{SpatialRecord, SpatialStudyKind};

use crate::ReportError;
use crate::plot::{draw_legend, drawn, register_font};

/// The grid's goals over flexion (y) and abduction (x), one panel per knee
/// angle of the grid (the records' own, most extended first): succeeded,
/// not reached (holdable), refused or not holdable; drawn into `path`.
pub fn plot_goals(records: &[SpatialRecord], path: &Path) -> Result<(), ReportError> {
    let grid: Vec<&SpatialRecord> =
        records.iter().filter(|r| r.trial.kind == SpatialStudyKind::Goals).collect();
    let mut knees: Vec<f64> = grid.iter().map(|r| r.trial.config.q_goal_rad[3]).collect();
    knees.sort_by(|a, b| b.total_cmp(a));
    knees.dedup();
    register_font()?;
    drawn(path, || {
        let root = BitMapBackend::new(path, (1000, 480)).into_drawing_area();
        root.fill(&WHITE)?;
        let panels = root.split_evenly((1, knees.len().max(1)));
        for (panel, knee) in panels.iter().zip(knees) {
            let mut chart = ChartBuilder::on(panel)
                .caption(format!("3D goal grid, knee {knee} rad"), ("sans-serif", 18))
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(50)
                .build_cartesian_2d(-0.4..0.4, 0.2..0.7)?;
            chart
                .configure_mesh()
                .x_desc("hip abduction (rad)")
                .y_desc("hip flexion (rad)")
                .label_style(("sans-serif", 13))
                .draw()?;
            let at = |f: &dyn Fn(&SpatialRecord) -> bool| {
                grid.iter()
                    .filter(|r| r.trial.config.q_goal_rad[3] == knee)
                    .filter(|r| f(r))
                    .map(|r| (r.trial.config.q_goal_rad[1], r.trial.config.q_goal_rad[0]))
                    .collect::<Vec<_>>()
            };
            chart
                .draw_series(
                    at(&|r| r.succeeded()).into_iter().map(|p| Circle::new(p, 7, BLUE.stroke_width(2))),
                )?
                .label("succeeded")
                .legend(|(x, y)| Circle::new((x + 9, y), 5, BLUE.stroke_width(2)));
            chart
                .draw_series(
                    at(&|r| !r.succeeded() && r.holdable && !r.summary.refused)
                        .into_iter()
                        .map(|p| Cross::new(p, 7, RED.stroke_width(2))),
                )?
                .label("holdable, not succeeded")
                .legend(|(x, y)| Cross::new((x + 9, y), 5, RED.stroke_width(2)));
            chart
                .draw_series(at(&|r| r.summary.refused || !r.holdable).into_iter().map(|(x, y)| {
                    Rectangle::new([(x - 0.015, y - 0.012), (x + 0.015, y + 0.012)], BLACK.stroke_width(1))
                }))?
                .label("refused or not holdable")
                .legend(|(x, y)| Rectangle::new([(x + 4, y - 4), (x + 14, y + 4)], BLACK.stroke_width(1)));
            draw_legend(&mut chart, SeriesLabelPosition::LowerRight)?;
        }
        root.present()?;
        Ok(())
    })
}
