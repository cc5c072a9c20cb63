//! Map pixels from block counts: the channels of the crop and of the whole-map view.

use crate::map::{BlockCounts, CellCounts};

/// Channels of the map views: `free, occupied, unknown, frontier, robots`.
pub const MAP_CHANNELS: usize = 5;

/// Paint one pixel (`at` in a `plane`-sized channel layout) from a block's counts.
#[inline]
fn paint_pixel(c: &CellCounts, line: f32, plane: usize, at: usize, out: &mut [u8]) {
    #[allow(clippy::cast_precision_loss)]
    let [unknown, free, occupied, uncertain, frontier] =
        [c.unknown, c.free, c.occupied, c.uncertain, c.frontier].map(|v| v as f32);
    let area = 255.0 / (unknown + free + occupied + uncertain);
    // Areas as fractions of the block; thin structures (walls, frontiers) as the fraction of a
    // line across the block, so a one-cell wall shows at full strength. Float-to-int casts
    // saturate, so values above 255 become 255.
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    {
        out[at] = (free * area + 0.5) as u8;
        out[plane + at] = (occupied * line + 0.5) as u8;
        out[2 * plane + at] = (unknown * area + 0.5) as u8;
        out[3 * plane + at] = (frontier * line + 0.5) as u8;
        out[4 * plane + at] = 0;
    }
}

fn line_scale(blocks: &BlockCounts) -> f32 {
    #[allow(clippy::cast_precision_loss)] // block sides are small integers
    let line = 255.0 / blocks.block_cells() as f32;
    line
}

/// Fill `out[c·side² + row·side + col]` from blocks `(x0 + col, y0 + row)`; off the map reads
/// as wall. Works row by row on contiguous runs of blocks.
pub(crate) fn paint(blocks: &BlockCounts, x0: i64, y0: i64, side: usize, out: &mut [u8]) {
    let plane = side * side;
    let line = line_scale(blocks);
    let counts = blocks.as_slice();
    let (bx, by) = (blocks.blocks_x(), blocks.blocks_y());
    for row in 0..side {
        #[allow(clippy::cast_possible_wrap)] // side ≤ 1024
        let y = y0 + row as i64;
        // Columns whose blocks lie on the map.
        #[allow(clippy::cast_possible_wrap)]
        let (lo, hi) = ((-x0).clamp(0, side as i64), (bx as i64 - x0).clamp(0, side as i64));
        #[allow(clippy::cast_sign_loss, clippy::cast_possible_truncation)]
        let (lo, hi) = (lo as usize, hi as usize);
        let on_map_row = usize::try_from(y).ok().filter(|&y| y < by);
        for col in 0..side {
            let at = row * side + col;
            match on_map_row {
                Some(y) if (lo..hi).contains(&col) => {
                    #[allow(
                        clippy::cast_sign_loss,
                        clippy::cast_possible_truncation,
                        clippy::cast_possible_wrap
                    )]
                    let x = (x0 + col as i64) as usize;
                    paint_pixel(&counts[y * bx + x], line, plane, at, out);
                }
                _ => {
                    for c in 0..5 {
                        out[c * plane + at] = 0;
                    }
                    out[plane + at] = 255;
                }
            }
        }
    }
}

/// Repaint the pixels of `dirty` blocks in a cached whole-map image of `side × side` pixels.
pub(crate) fn repaint(blocks: &BlockCounts, dirty: &[u32], side: usize, image: &mut [u8]) {
    let plane = side * side;
    let line = line_scale(blocks);
    let bx = blocks.blocks_x();
    for &b in dirty {
        let (x, y) = (b as usize % bx, b as usize / bx);
        if x < side && y < side {
            paint_pixel(&blocks.as_slice()[b as usize], line, plane, y * side + x, image);
        }
    }
}
