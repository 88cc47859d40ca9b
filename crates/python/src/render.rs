//! The environment's Gymnasium `render()` (rgb_array mode): a top-down picture of the
//! episode drawn with tiny-skia. It only reads the environment; nothing here feeds back
//! into observations or rewards.

use glam::Vec2;
use omninav_env::OmniWheel;
use omninav_env::world::{Bounds, Part};
use tiny_skia::{Color, FillRule, LineCap, Paint, Path, PathBuilder, Pixmap, Stroke, Transform};

type Rgb = [u8; 3];

const BORDER: Rgb = [40, 40, 40];
const STATIC: Rgb = [150, 150, 150];
const MOVER_PATH: Rgb = [255, 205, 160];
const MOVER: Rgb = [240, 130, 20];
const TARGET: Rgb = [40, 170, 60];
const TARGET_REACHED: Rgb = [200, 235, 200];
const ROBOT: Rgb = [40, 90, 220];
const HEADING: Rgb = [10, 20, 60];
const HIT: Rgb = [220, 30, 30];

/// The episode's map seen from above as an RGB image: `height` rows of `width` pixels,
/// 3 bytes per pixel, row 0 at the top (max y), equal aspect (letterboxed).
///
/// Draws the map border, static obstacles (grey), each mover's segment (faint) and disc
/// (orange), the targets (current filled green, reached ones pale, later ones outlined),
/// the LiDAR hit points (red) and the robot's footprint (blue) with its heading.
///
/// A zero size, or one too large for a pixmap, gives an empty `Vec`.
pub fn render(env: &OmniWheel, width: u32, height: u32) -> Vec<u8> {
    let Some(mut pixmap) = Pixmap::new(width, height) else {
        return Vec::new();
    };
    pixmap.fill(Color::WHITE);
    // An unusable map (validation rules it out) still gives a blank image of the size
    // asked for, rather than an error from `render()`.
    if let Some(view) = View::new(&env.scenario().bounds, width, height) {
        draw(&mut pixmap, &view, env);
    }
    // Every pixel is opaque (opaque background, source-over painting), so premultiplied
    // RGBA equals plain RGBA and dropping alpha loses nothing.
    pixmap
        .data()
        .chunks_exact(4)
        .flat_map(|px| [px[0], px[1], px[2]])
        .collect()
}

fn draw(pixmap: &mut Pixmap, v: &View, env: &OmniWheel) {
    let scenario = env.scenario();
    let unit = v.unit;

    // Segments first, so every disc sits on top of them.
    for m in &scenario.moving_obstacles {
        let segment = v.poly([m.start, m.end], false);
        stroke(pixmap, segment, MOVER_PATH, 1.5 * unit);
    }

    // `parts()` fails only on a shape that validation already rejected.
    for part in scenario
        .static_obstacles
        .iter()
        .flat_map(|s| s.parts().unwrap_or_default())
    {
        let path = match part {
            Part::Disc { center, radius } => v.circle(center, radius),
            Part::Convex(c) => v.poly(c.vertices().iter().copied(), true),
        };
        fill(pixmap, path, STATIC);
    }

    let r = env.config().episode.target_radius;
    let current = env.current_target();
    for (i, t) in scenario.targets.iter().enumerate() {
        let path = v.circle(*t, r);
        match i.cmp(&current) {
            std::cmp::Ordering::Less => fill(pixmap, path, TARGET_REACHED),
            std::cmp::Ordering::Equal => fill(pixmap, path, TARGET),
            std::cmp::Ordering::Greater => stroke(pixmap, path, TARGET, 2.0 * unit),
        }
    }

    for m in env.world().movers() {
        fill(pixmap, v.circle(m.position, m.radius), MOVER);
    }

    // One path for all the dots: one rasteriser pass rather than one per beam.
    let pose = env.pose();
    let mut hits = PathBuilder::new();
    let points = env
        .scan()
        .hit_points(env.lidar(), pose.position(), pose.theta);
    for p in points {
        if let Some((x, y)) = v.px(p) {
            hits.push_circle(x, y, 1.5 * unit);
        }
    }
    fill(pixmap, hits.finish(), HIT);

    let h = env.config().robot.footprint.half_extents();
    let corners = [
        Vec2::new(h.x, h.y),
        Vec2::new(-h.x, h.y),
        Vec2::new(-h.x, -h.y),
        Vec2::new(h.x, -h.y),
    ];
    let body = v.poly(corners.map(|c| pose.to_world(c)), true);
    fill(pixmap, body, ROBOT);
    // Past the front edge, so the heading still shows when the robot is a few pixels.
    let nose = pose.to_world(Vec2::new(h.x * 1.4, 0.0));
    let heading = v.poly([pose.position(), nose], false);
    stroke(pixmap, heading, HEADING, 2.0 * unit);

    let (lo, hi) = (scenario.bounds.min, scenario.bounds.max);
    let walls = [lo, Vec2::new(hi.x, lo.y), hi, Vec2::new(lo.x, hi.y)];
    stroke(pixmap, v.poly(walls, true), BORDER, 2.0 * unit);
}

/// World metres to pixels: one scale for both axes, y flipped, the map centred.
struct View {
    top_left: Vec2,
    scale: f32,
    offset: Vec2,
    /// Pixels per line-width unit, so lines and dots grow with the image.
    unit: f32,
}

impl View {
    fn new(bounds: &Bounds, width: u32, height: u32) -> Option<Self> {
        let (w, h) = (width as f32, height as f32);
        let unit = (w.min(h) / 480.0).max(0.5);
        // Room for the half of the border stroke that lies outside the map.
        let margin = (2.0 * unit + 1.0).min(w.min(h) / 4.0);
        let size = bounds.size();
        let scale = ((w - 2.0 * margin) / size.x).min((h - 2.0 * margin) / size.y);
        let top_left = Vec2::new(bounds.min.x, bounds.max.y);
        if !(scale.is_finite() && scale > 0.0 && top_left.is_finite()) {
            return None;
        }
        Some(Self {
            top_left,
            scale,
            offset: (Vec2::new(w, h) - size * scale) / 2.0,
            unit,
        })
    }

    /// Pixel coordinates of world point `p`; `None` when not finite, so one bad value
    /// drops one shape instead of reaching the rasteriser.
    fn px(&self, p: Vec2) -> Option<(f32, f32)> {
        let d = p - self.top_left;
        let q = self.offset + Vec2::new(d.x, -d.y) * self.scale;
        q.is_finite().then_some((q.x, q.y))
    }

    fn circle(&self, center: Vec2, radius: f32) -> Option<Path> {
        let (x, y) = self.px(center)?;
        PathBuilder::from_circle(x, y, radius * self.scale)
    }

    /// A polygon (`closed`) or a polyline through world points.
    fn poly(&self, points: impl IntoIterator<Item = Vec2>, closed: bool) -> Option<Path> {
        let mut b = PathBuilder::new();
        for (i, p) in points.into_iter().enumerate() {
            let (x, y) = self.px(p)?;
            if i == 0 {
                b.move_to(x, y);
            } else {
                b.line_to(x, y);
            }
        }
        if closed {
            b.close();
        }
        b.finish()
    }
}

fn paint([r, g, b]: Rgb) -> Paint<'static> {
    let mut paint = Paint::default();
    paint.set_color_rgba8(r, g, b, 255);
    paint
}

fn fill(pixmap: &mut Pixmap, path: Option<Path>, color: Rgb) {
    if let Some(path) = path {
        let (paint, rule) = (paint(color), FillRule::Winding);
        pixmap.fill_path(&path, &paint, rule, Transform::identity(), None);
    }
}

fn stroke(pixmap: &mut Pixmap, path: Option<Path>, color: Rgb, width: f32) {
    if let Some(path) = path {
        let stroke = Stroke {
            width,
            line_cap: LineCap::Round,
            ..Stroke::default()
        };
        pixmap.stroke_path(&path, &paint(color), &stroke, Transform::identity(), None);
    }
}
