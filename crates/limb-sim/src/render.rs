//! An RGB picture of the world: platform, leg, effectors, their equilibrium
//! positions and, optionally, the goal pose. Pure Rust (convex polygons
//! filled pixel by pixel), so headless runs can record videos without any
//! system library.

use nalgebra::Vector2;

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

struct Canvas {
    img: Image,
    scale: f64,
}

impl Canvas {
    fn px(&self, p: Vector2<f64>) -> Vector2<f64> {
        Vector2::new((p.x - VIEW[0]) * self.scale, (VIEW[3] - p.y) * self.scale)
    }

    /// Fill the convex polygon `pts` (world frame, either winding).
    fn fill(&mut self, pts: &[Vector2<f64>], color: [u8; 3]) {
        if pts.len() < 3 {
            return;
        }
        let p: Vec<Vector2<f64>> = pts.iter().map(|&q| self.px(q)).collect();
        let (w, h) = (self.img.width as f64, self.img.height as f64);
        let x0 = p.iter().map(|q| q.x).fold(f64::INFINITY, f64::min).floor().max(0.0);
        let x1 = p.iter().map(|q| q.x).fold(f64::NEG_INFINITY, f64::max).ceil().min(w);
        let y0 = p.iter().map(|q| q.y).fold(f64::INFINITY, f64::min).floor().max(0.0);
        let y1 = p.iter().map(|q| q.y).fold(f64::NEG_INFINITY, f64::max).ceil().min(h);
        if x0 >= x1 || y0 >= y1 {
            return;
        }
        for y in y0 as usize..y1 as usize {
            for x in x0 as usize..x1 as usize {
                let c = Vector2::new(x as f64 + 0.5, y as f64 + 0.5);
                let mut sign = 0.0f64;
                let inside = (0..p.len()).all(|k| {
                    let (a, b) = (p[k], p[(k + 1) % p.len()]);
                    let cross = (b - a).perp(&(c - a));
                    if cross.abs() < 1e-12 {
                        return true;
                    }
                    if sign == 0.0 {
                        sign = cross.signum();
                    }
                    cross.signum() == sign
                });
                if inside {
                    let i = 3 * (y * self.img.width + x);
                    self.img.rgb[i..i + 3].copy_from_slice(&color);
                }
            }
        }
    }

    /// A segment `a`-`b` of width `w_m` as a filled quadrilateral.
    fn segment(&mut self, a: Vector2<f64>, b: Vector2<f64>, w_m: f64, color: [u8; 3]) {
        let d = b - a;
        let len = d.norm();
        if len <= 0.0 {
            return;
        }
        let n = Vector2::new(-d.y, d.x) * (0.5 * w_m / len);
        self.fill(&[a + n, b + n, b - n, a - n], color);
    }

    fn square(&mut self, c: Vector2<f64>, half_m: f64, color: [u8; 3]) {
        let h = half_m;
        let pts = [(-h, -h), (h, -h), (h, h), (-h, h)].map(|(x, y)| c + Vector2::new(x, y));
        self.fill(&pts, color);
    }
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
    let mut rgb = Vec::with_capacity(width * height * 3);
    for _ in 0..width * height {
        rgb.extend_from_slice(&SKY);
    }
    let mut c = Canvas { img: Image { width, height, rgb }, scale };
    let cfg = world.config();
    // The platforms under the leg and under the trunk, as the world builds
    // them.
    for b in [cfg.leg_platform(), cfg.trunk_platform()] {
        let ([x0, x1], [y0, y1]) = (b.range(0), b.range(1));
        c.fill(
            &[Vector2::new(x0, y1), Vector2::new(x1, y1), Vector2::new(x1, y0), Vector2::new(x0, y0)],
            PLATFORM,
        );
    }
    let outlines = world.outlines();
    let limb = world.limb_outline_count();
    for (k, o) in outlines.iter().enumerate() {
        c.fill(o, if k < limb { LEG } else { EFFECTOR });
    }
    if let Some(g) = goal_rad {
        if g.len() != world.num_links() {
            return Err(config_err("goal_rad", format!("needs one angle per link ({})", world.num_links())));
        }
        let mut joint = Vector2::zeros();
        for (q, len) in g.iter().zip(world.link_lengths_m()) {
            let next = joint + Vector2::new(q.cos(), q.sin()) * *len;
            c.segment(joint, next, 0.012, GOAL);
            joint = next;
        }
    }
    for x in world.equilibrium() {
        c.square(x, 0.012, EQUILIBRIUM);
    }
    Ok(c.img)
}
