//! RGB images of an environment: belief map (and the safe region of the `safe_region` frontier
//! model), frontiers, lidar end-points, robots with their paths and goals, in the colours of
//! [`LEGEND`] and [`ROBOT_COLOURS`].
//!
//! Rendering reads every pixel's cell, so it costs O(image); it runs only when asked, never
//! inside the step. Images are row 0 = north (top), as image viewers expect.

use std::path::Path;

use crate::error::{CoreError, Result};
use crate::frontier::bresenham;
use crate::map::CellState;
use crate::sim::Sim;

/// What to draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RenderOptions {
    /// Draw walls of the ground truth the robots have not seen yet (dimmed).
    pub show_truth: bool,
    /// Draw each beam's end-point.
    pub show_scan: bool,
    /// Longest side of the image in pixels (the map is scaled by an integer factor to fit).
    pub max_side: usize,
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self { show_truth: false, show_scan: true, max_side: 800 }
    }
}

/// An 8-bit RGB image, rows top to bottom.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Image {
    /// Pixels per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// `height × width × 3` bytes.
    pub rgb: Vec<u8>,
}

const UNKNOWN: [u8; 3] = [128, 128, 128];
const FREE: [u8; 3] = [250, 250, 250];
const OCCUPIED: [u8; 3] = [20, 20, 20];
const UNCERTAIN: [u8; 3] = [185, 185, 185];
const HIDDEN_WALL: [u8; 3] = [95, 95, 125];
const FRONTIER: [u8; 3] = [255, 120, 0];
const SCAN: [u8; 3] = [0, 190, 60];
const HEADING: [u8; 3] = [255, 255, 255];
const SAFE: [u8; 3] = [200, 212, 228];

/// The colours of the map, as a legend names them (robots have [`ROBOT_COLOURS`]).
pub const LEGEND: &[(&str, [u8; 3])] = &[
    ("unknown", UNKNOWN),
    ("free", FREE),
    ("occupied", OCCUPIED),
    ("uncertain", UNCERTAIN),
    ("frontier", FRONTIER),
    ("lidar return", SCAN),
    ("unseen wall (truth)", HIDDEN_WALL),
    ("safe region", SAFE),
];

/// One colour per robot (robot `i` has colour `i mod 8`): distinct from each other and from
/// the map's colours, drawn as the disc, its path since reset (lighter) and its goal (a cross).
pub const ROBOT_COLOURS: [[u8; 3]; 8] = [
    [30, 90, 255],
    [220, 30, 60],
    [150, 60, 200],
    [0, 150, 170],
    [200, 160, 0],
    [230, 60, 200],
    [110, 70, 30],
    [40, 40, 140],
];

/// `c` halfway to white: the path behind a robot.
fn lighter(c: [u8; 3]) -> [u8; 3] {
    c.map(|v| u8::midpoint(v, u8::MAX))
}

impl Image {
    fn put(&mut self, x: i64, y: i64, c: [u8; 3]) {
        let (Ok(x), Ok(y)) = (usize::try_from(x), usize::try_from(y)) else { return };
        if x < self.width && y < self.height {
            let at = (y * self.width + x) * 3;
            self.rgb[at..at + 3].copy_from_slice(&c);
        }
    }

    /// Write as PNG.
    pub fn write_png(&self, path: &Path) -> Result<()> {
        let file = std::fs::File::create(path)
            .map_err(|e| CoreError::Io { path: path.to_owned(), source: e })?;
        let (w, h) = (
            u32::try_from(self.width).unwrap_or(u32::MAX),
            u32::try_from(self.height).unwrap_or(u32::MAX),
        );
        let mut enc = png::Encoder::new(std::io::BufWriter::new(file), w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let io = |e: png::EncodingError| CoreError::Io {
            path: path.to_owned(),
            source: std::io::Error::other(e.to_string()),
        };
        let mut writer = enc.write_header().map_err(io)?;
        writer.write_image_data(&self.rgb).map_err(io)?;
        writer.finish().map_err(io)
    }
}

impl Sim {
    /// Draw the current state: the team's map, or robot 0's own map when each robot keeps one
    /// (`map.sharing`), with every robot on it.
    pub fn render(&self, opts: RenderOptions) -> Image {
        let spec = *self.belief().spec();
        let (w, h) = (spec.width(), spec.height());
        let longest = w.max(h);
        let max_side = opts.max_side.max(16);
        // Integer scale: up for small maps, down for large ones.
        let (up, down) = if longest <= max_side {
            ((max_side / longest).max(1), 1)
        } else {
            (1, longest.div_ceil(max_side))
        };
        let (iw, ih) = (w * up / down, h * up / down);
        let mut img =
            Image { width: iw.max(1), height: ih.max(1), rgb: vec![0; iw.max(1) * ih.max(1) * 3] };
        let truth = self.truth().occupied();
        // The safe-region model's grid, drawn solid as in Visser & Slamet's figures.
        let safe = self.safe_belief_of(0);
        for py in 0..img.height {
            for px in 0..img.width {
                let ix = (px * down / up).min(w - 1);
                let iy = (h - 1).saturating_sub(py * down / up);
                let i = spec.index(ix, iy);
                let c = if self.frontier().contains(i) {
                    FRONTIER
                } else {
                    match self.belief().state(i) {
                        CellState::Unknown if opts.show_truth && truth[i] => HIDDEN_WALL,
                        CellState::Unknown => UNKNOWN,
                        CellState::Free if safe.is_some_and(|s| s.state(i) == CellState::Free) => {
                            SAFE
                        }
                        CellState::Free => FREE,
                        CellState::Occupied => OCCUPIED,
                        CellState::Uncertain => UNCERTAIN,
                    }
                };
                let at = (py * img.width + px) * 3;
                img.rgb[at..at + 3].copy_from_slice(&c);
            }
        }
        #[allow(clippy::cast_precision_loss)]
        let scale = up as f64 / down as f64 / spec.resolution();
        let [ox, oy] = spec.origin();
        #[allow(clippy::cast_possible_truncation, clippy::cast_precision_loss)]
        let height = img.height as f64;
        #[allow(clippy::cast_possible_truncation)]
        let to_px = |x: f64, y: f64| -> (i64, i64) {
            (((x - ox) * scale).floor() as i64, (height - (y - oy) * scale).floor() as i64)
        };
        if opts.show_scan {
            let offsets = self.lidar_offsets();
            for scan in self.scans() {
                for ((&r, &ret), off) in scan.ranges.iter().zip(&scan.returned).zip(&offsets) {
                    if ret {
                        let a = scan.pose[2] + off;
                        let (x, y) = to_px(
                            scan.pose[0] + f64::from(r) * a.cos(),
                            scan.pose[1] + f64::from(r) * a.sin(),
                        );
                        img.put(x, y, SCAN);
                    }
                }
            }
        }
        let radius = self.config().robot.radius;
        #[allow(clippy::cast_possible_truncation)]
        let r = ((radius * scale).ceil() as i64).max(2);
        let colour = |i: usize| ROBOT_COLOURS[i % ROBOT_COLOURS.len()];
        for (i, trail) in self.trails().iter().enumerate() {
            let c = lighter(colour(i));
            for pair in trail.windows(2) {
                let (a, b) = (to_px(pair[0][0], pair[0][1]), to_px(pair[1][0], pair[1][1]));
                bresenham(a, b, |x, y| img.put(x, y, c));
            }
        }
        for (i, goal) in self.goals().iter().enumerate() {
            if let Some([gx, gy]) = goal {
                let (x, y) = to_px(*gx, *gy);
                for k in -r..=r {
                    for (dx, dy) in [(k, k), (k, -k)] {
                        img.put(x + dx, y + dy, colour(i));
                    }
                }
            }
        }
        for (i, p) in self.poses().iter().enumerate() {
            let (cx, cy) = to_px(p[0], p[1]);
            for dy in -r..=r {
                for dx in -r..=r {
                    if dx * dx + dy * dy <= r * r {
                        img.put(cx + dx, cy + dy, colour(i));
                    }
                }
            }
            for k in 0..=r {
                #[allow(clippy::cast_precision_loss, clippy::cast_possible_truncation)]
                let (hx, hy) = (
                    (k as f64 * p[2].cos()).round() as i64,
                    (k as f64 * p[2].sin()).round() as i64,
                );
                img.put(cx + hx, cy - hy, HEADING);
            }
        }
        img
    }
}
