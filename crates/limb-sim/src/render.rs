//! An RGB picture of the world: platform, leg, effectors, their equilibrium
//! positions and, optionally, the goal pose. Drawn by plotters' bitmap
//! backend into the image's buffer (pure Rust, no system library), so
//! headless runs can record videos.

use nalgebra::Vector2;
use plotters::coord::Shift;
use plotters::prelude::{
    BitMapBackend, DrawingArea, DrawingAreaErrorKind, IntoDrawingArea, Polygon, RGBColor,
};
use plotters::style::Color;

use crate::error::{SimError, config_err};
use crate::world::SimWorld;

/// An RGB image, row-major from the top-left, 3 bytes per pixel.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Image {
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// `height * width * 3` bytes.
    pub rgb: Vec<u8>,
}

/// The world window drawn, m: x from -0.35 to 1.05, y from -0.35 to 0.7
/// (hip at the origin; the leg is 0.98 m long in the paper's preset).
const VIEW: [f64; 4] = [-0.35, 1.05, -0.35, 0.7];

const SKY: [u8; 3] = [250, 250, 250];
const PLATFORM: [u8; 3] = [150, 150, 150];
const LEG: [u8; 3] = [222, 170, 135];
const EFFECTOR: [u8; 3] = [40, 90, 200];
const EQUILIBRIUM: [u8; 3] = [220, 40, 40];
const GOAL: [u8; 3] = [30, 160, 60];

/// The picture being drawn: plotters' bitmap backend on the image's RGB
/// buffer, in pixels, with the world-to-pixel scale.
struct Canvas<'a> {
    area: DrawingArea<BitMapBackend<'a>, Shift>,
    scale: f64,
}

impl Canvas<'_> {
    fn px(&self, p: Vector2<f64>) -> (i32, i32) {
        let x = (p.x - VIEW[0]) * self.scale;
        let y = (VIEW[3] - p.y) * self.scale;
        (x.round() as i32, y.round() as i32)
    }

    /// Fill the polygon `pts` (world frame, either winding) with `color`,
    /// without anti-aliasing (every pixel drawn is exactly the colour).
    fn fill(&self, pts: &[Vector2<f64>], color: [u8; 3]) -> Result<(), SimError> {
        if pts.len() < 3 {
            return Ok(());
        }
        let p: Vec<(i32, i32)> = pts.iter().map(|&q| self.px(q)).collect();
        let style = RGBColor(color[0], color[1], color[2]).filled();
        self.area.draw(&Polygon::new(p, style)).map_err(draw_err)
    }

    /// A segment `a`-`b` of width `w_m` as a filled quadrilateral.
    fn segment(&self, a: Vector2<f64>, b: Vector2<f64>, w_m: f64, color: [u8; 3]) -> Result<(), SimError> {
        let d = b - a;
        let len = d.norm();
        if len <= 0.0 {
            return Ok(());
        }
        let n = Vector2::new(-d.y, d.x) * (0.5 * w_m / len);
        self.fill(&[a + n, b + n, b - n, a - n], color)
    }

    fn square(&self, c: Vector2<f64>, half_m: f64, color: [u8; 3]) -> Result<(), SimError> {
        let h = half_m;
        let pts = [(-h, -h), (h, -h), (h, h), (-h, h)].map(|(x, y)| c + Vector2::new(x, y));
        self.fill(&pts, color)
    }
}

/// A drawing error of plotters' backend (a buffer of the wrong size, which
/// [`render`] rules out).
fn draw_err<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> SimError {
    SimError::Simulation(format!("render: {e}"))
}

/// Draw `world` into a `width` x `height` image. With `goal_rad` (one
/// angle per link), the goal pose of the limb's links is drawn as a green
/// line. Sizes must be 16 to 4096 pixels.
pub fn render(
    world: &SimWorld,
    width: usize,
    height: usize,
    goal_rad: Option<&[f64]>,
) -> Result<Image, SimError> {
    for (name, v) in [("width", width), ("height", height)] {
        if !(16..=4096).contains(&v) {
            return Err(config_err(name, format!("must be 16 to 4096 pixels, got {v}")));
        }
    }
    let scale = (width as f64 / (VIEW[1] - VIEW[0])).min(height as f64 / (VIEW[3] - VIEW[2]));
    let mut rgb = vec![0; width * height * 3];
    {
        // The sizes are at most 4096, so they fit in u32.
        let backend = BitMapBackend::with_buffer(&mut rgb, (width as u32, height as u32));
        let c = Canvas { area: backend.into_drawing_area(), scale };
        c.area.fill(&RGBColor(SKY[0], SKY[1], SKY[2])).map_err(draw_err)?;
        draw(&c, world, goal_rad)?;
        c.area.present().map_err(draw_err)?;
    }
    Ok(Image { width, height, rgb })
}

/// The world's parts onto `c`: the platforms, the limb and the effectors,
/// the goal line, the equilibrium markers.
fn draw(c: &Canvas<'_>, world: &SimWorld, goal_rad: Option<&[f64]>) -> Result<(), SimError> {
    let cfg = world.config();
    // The platforms under the leg and under the trunk, as the world builds
    // them.
    for b in [cfg.leg_platform(), cfg.trunk_platform()] {
        let ([x0, x1], [y0, y1]) = (b.range(0), b.range(1));
        c.fill(
            &[Vector2::new(x0, y1), Vector2::new(x1, y1), Vector2::new(x1, y0), Vector2::new(x0, y0)],
            PLATFORM,
        )?;
    }
    let outlines = world.outlines();
    let limb = world.limb_outline_count();
    for (k, o) in outlines.iter().enumerate() {
        c.fill(o, if k < limb { LEG } else { EFFECTOR })?;
    }
    if let Some(g) = goal_rad {
        if g.len() != world.num_links() {
            return Err(config_err("goal_rad", format!("needs one angle per link ({})", world.num_links())));
        }
        let mut joint = Vector2::zeros();
        for (q, len) in g.iter().zip(world.link_lengths_m()) {
            let next = joint + Vector2::new(q.cos(), q.sin()) * *len;
            c.segment(joint, next, 0.012, GOAL)?;
            joint = next;
        }
    }
    for x in world.equilibrium() {
        c.square(x, 0.012, EQUILIBRIUM)?;
    }
    Ok(())
}
