//! The colour bar of a weights picture (spec §11): the ramp from 0 (bottom) to 1 (top) in the
//! picture's bottom-right corner, with tick marks at 0, ½ and 1 and the digits 0 and 1 beside
//! the end marks, drawn into the RGBA rows of `--render` after they are read back (tiny bitmap
//! digits of its own, no font). Everything scales with the picture: one unit is a pixel below
//! 600 pixels on the shorter side, two from 600 to 899, and so on.

/// Digits 5 wide and 7 tall, one row per byte, the leftmost pixel in bit 4.
const GLYPH_ZERO: [u8; 7] = [
    0b01110, 0b10001, 0b10011, 0b10101, 0b11001, 0b10001, 0b01110,
];
const GLYPH_ONE: [u8; 7] = [
    0b00100, 0b01100, 0b00100, 0b00100, 0b00100, 0b00100, 0b01110,
];

/// Where the bar and its marks go in a picture.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ColourBar {
    /// Pixels per unit of the layout (digits are 5 × 7 units).
    pub unit: usize,
    /// The bar's columns `x0..x1` and rows `y0..y1` (exclusive ends); row `y0` is weight 1,
    /// row `y1 − 1` weight 0.
    pub x0: usize,
    pub x1: usize,
    pub y0: usize,
    pub y1: usize,
    /// The box of everything drawn (bar, marks, digits): `(x0, y0, x1, y1)`, exclusive ends.
    pub extent: (usize, usize, usize, usize),
}

/// Ticks are this many units long (the ½ tick half as long); digits stand this far from them.
const TICK: usize = 4;
const GAP: usize = 2;

impl ColourBar {
    /// The layout for a picture of `size`, or `None` when it is too small to hold one
    /// (under 48 pixels wide or tall).
    pub fn layout(size: (u32, u32)) -> Option<ColourBar> {
        let (width, height) = (size.0 as usize, size.1 as usize);
        if width < 48 || height < 48 {
            return None;
        }
        let unit = (width.min(height) / 300).max(1);
        let margin = 6 * unit;
        let bar_width = 6 * unit;
        let bar_height = (height / 4).max(12 * unit);
        let x1 = width - margin;
        let x0 = x1 - bar_width;
        let y1 = height - margin;
        let y0 = y1 - bar_height;
        let left = x0 - (TICK + GAP + 5) * unit;
        let top = y0 - 3 * unit;
        Some(ColourBar {
            unit,
            x0,
            x1,
            y0,
            y1,
            extent: (left, top, x1, y1 + 4 * unit),
        })
    }

    /// The weight a row of the bar shows (0 at the bottom row, 1 at the top).
    pub fn value_at_row(&self, y: usize) -> f64 {
        (self.y1 - 1 - y) as f64 / (self.y1 - self.y0 - 1) as f64
    }

    /// Draws the bar with `ramp`'s colours and white marks into `rgba` (RGBA rows, top row
    /// first, of a picture of `size`).
    pub fn draw(&self, rgba: &mut [u8], size: (u32, u32), ramp: impl Fn(f64) -> [u8; 3]) {
        let width = size.0 as usize;
        let mut put = |x: usize, y: usize, [r, g, b]: [u8; 3]| {
            let k = 4 * (y * width + x);
            if let Some(pixel) = rgba.get_mut(k..k + 4) {
                pixel.copy_from_slice(&[r, g, b, 255]);
            }
        };
        for y in self.y0..self.y1 {
            let colour = ramp(self.value_at_row(y));
            for x in self.x0..self.x1 {
                put(x, y, colour);
            }
        }
        let u = self.unit;
        const WHITE: [u8; 3] = [255, 255, 255];
        // Ticks: at 1 (the top row down), ½ and 0 (the bottom row up), to the bar's left.
        let middle = (self.y0 + self.y1) / 2 - u / 2;
        for (row, length) in [(self.y0, TICK), (middle, TICK / 2), (self.y1 - u, TICK)] {
            for y in row..row + u {
                for x in self.x0 - length * u..self.x0 {
                    put(x, y, WHITE);
                }
            }
        }
        // Digits left of the end ticks, centred on them.
        let digit_x = self.x0 - (TICK + GAP + 5) * u;
        for (glyph, tick_row) in [(GLYPH_ONE, self.y0), (GLYPH_ZERO, self.y1 - u)] {
            let top = (tick_row + u / 2).saturating_sub(7 * u / 2);
            for (gy, bits) in glyph.iter().enumerate() {
                for gx in 0..5 {
                    if bits & (0b10000 >> gx) != 0 {
                        for y in top + gy * u..top + (gy + 1) * u {
                            for x in digit_x + gx * u..digit_x + (gx + 1) * u {
                                put(x, y, WHITE);
                            }
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pixel(rgba: &[u8], width: usize, x: usize, y: usize) -> [u8; 3] {
        let k = 4 * (y * width + x);
        [rgba[k], rgba[k + 1], rgba[k + 2]]
    }

    #[test]
    fn the_bar_runs_from_0_at_the_bottom_to_1_at_the_top_with_both_digits() {
        let size = (800, 600);
        let bar = ColourBar::layout(size).expect("room for a bar");
        assert_eq!(bar.unit, 2, "600 pixels high: two pixels a unit");
        let mut rgba = vec![0u8; 800 * 600 * 4];
        // A ramp that is never the picture's black, so that every row drawn shows.
        let ramp = |t: f64| {
            [
                (t * 255.0).round() as u8,
                255 - (t * 255.0).round() as u8,
                7,
            ]
        };
        bar.draw(&mut rgba, size, ramp);
        let x = (bar.x0 + bar.x1) / 2;
        assert_eq!(pixel(&rgba, 800, x, bar.y0), [255, 0, 7], "top row is 1");
        assert_eq!(
            pixel(&rgba, 800, x, bar.y1 - 1),
            [0, 255, 7],
            "bottom row is 0"
        );
        let (left, top, right, bottom) = bar.extent;
        assert!(right <= 800 && bottom <= 600, "inside the picture");
        // White pixels of the two digits, above and below the bar's middle.
        let white_in = |y0: usize, y1: usize| {
            (y0..y1)
                .flat_map(|y| (left..bar.x0).map(move |x| (x, y)))
                .filter(|&(x, y)| pixel(&rgba, 800, x, y) == [255, 255, 255])
                .count()
        };
        let middle = (bar.y0 + bar.y1) / 2;
        assert!(
            white_in(top, bar.y0 + 10) > 20,
            "the 1 and its tick are drawn at the top"
        );
        assert!(
            white_in(bar.y1 - 10, bottom) > 20,
            "the 0 and its tick are drawn at the bottom"
        );
        assert!(white_in(middle - 4, middle + 4) > 0, "the ½ tick is drawn");
        assert!(
            ColourBar::layout((40, 300)).is_none(),
            "no room in a 40-pixel-wide picture"
        );
    }
}
