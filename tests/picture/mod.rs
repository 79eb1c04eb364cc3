//! Pictures for the render and window tests: PNG decoding (the program's own and
//! ImageMagick's), what is lit, where it is, and comparison against reference images.

#![allow(dead_code)] // each test file uses its own subset

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The project's own default figure (spec §10): tests with it need no course data (the course
/// files' paths are in tests/course/data.rs).
pub const FIGURE_MESH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/figure.obj");
pub const FIGURE_MOTION: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/figure.bvh");
pub const BINARY: &str = env!("CARGO_BIN_EXE_personviewer");

/// An 8-bit RGB picture.
#[derive(Clone, Debug, PartialEq)]
pub struct Picture {
    pub width: usize,
    pub height: usize,
    pub rgb: Vec<u8>,
}

/// A pixel is lit when any channel is above this: the background is exactly black.
pub const LIT: u8 = 8;

impl Picture {
    pub fn decode(bytes: &[u8]) -> Picture {
        let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
        let mut reader = decoder.read_info().expect("a PNG header");
        let mut data = vec![0; reader.output_buffer_size().expect("a sane PNG size")];
        let info = reader.next_frame(&mut data).expect("PNG image data");
        let (width, height) = (info.width as usize, info.height as usize);
        let channels = info.color_type.samples();
        let rgb = data[..info.buffer_size()]
            .chunks_exact(channels)
            .flat_map(|p| match channels {
                1 | 2 => [p[0], p[0], p[0]],
                _ => [p[0], p[1], p[2]],
            })
            .collect();
        Picture { width, height, rgb }
    }

    pub fn read(path: &Path) -> Picture {
        let bytes = std::fs::read(path)
            .unwrap_or_else(|e| panic!("cannot read picture {}: {e}", path.display()));
        Picture::decode(&bytes)
    }

    pub fn pixel(&self, x: usize, y: usize) -> [u8; 3] {
        let k = 3 * (y * self.width + x);
        [self.rgb[k], self.rgb[k + 1], self.rgb[k + 2]]
    }

    pub fn is_lit(&self, x: usize, y: usize) -> bool {
        self.pixel(x, y).iter().any(|&c| c > LIT)
    }

    pub fn lit_count(&self) -> usize {
        self.rgb
            .chunks_exact(3)
            .filter(|p| p.iter().any(|&c| c > LIT))
            .count()
    }

    /// The box of lit pixels: (x0, y0, x1, y1) inclusive, or None for a black picture.
    pub fn lit_bounds(&self) -> Option<(usize, usize, usize, usize)> {
        let mut b: Option<(usize, usize, usize, usize)> = None;
        for y in 0..self.height {
            for x in 0..self.width {
                if self.is_lit(x, y) {
                    b = Some(match b {
                        None => (x, y, x, y),
                        Some((x0, y0, x1, y1)) => (x0.min(x), y0.min(y), x1.max(x), y1.max(y)),
                    });
                }
            }
        }
        b
    }

    /// Centre of the lit pixels.
    pub fn lit_centre(&self) -> Option<(f64, f64)> {
        let (mut sx, mut sy, mut n) = (0.0, 0.0, 0.0);
        for y in 0..self.height {
            for x in 0..self.width {
                if self.is_lit(x, y) {
                    sx += x as f64;
                    sy += y as f64;
                    n += 1.0;
                }
            }
        }
        (n > 0.0).then(|| (sx / n, sy / n))
    }

    /// How many pixels have each grey level (the red channel; the pictures are grey).
    pub fn grey_histogram(&self) -> [usize; 256] {
        let mut counts = [0; 256];
        for p in self.rgb.chunks_exact(3) {
            counts[p[0] as usize] += 1;
        }
        counts
    }

    /// Distinct grey levels among lit pixels.
    pub fn grey_levels(&self) -> usize {
        let mut seen = [false; 256];
        for p in self.rgb.chunks_exact(3) {
            if p.iter().any(|&c| c > LIT) {
                seen[p[0] as usize] = true;
            }
        }
        seen.iter().filter(|&&s| s).count()
    }

    /// Pixels whose colour differs from `other`'s by more than `tolerance` in some channel.
    pub fn differing_pixels(&self, other: &Picture, tolerance: u8) -> usize {
        assert_eq!(
            (self.width, self.height),
            (other.width, other.height),
            "pictures of different sizes"
        );
        self.rgb
            .chunks_exact(3)
            .zip(other.rgb.chunks_exact(3))
            .filter(|(a, b)| {
                a.iter()
                    .zip(b.iter())
                    .any(|(x, y)| x.abs_diff(*y) > tolerance)
            })
            .count()
    }

    /// |self − other| per channel, as a picture.
    pub fn difference(&self, other: &Picture) -> Picture {
        Picture {
            width: self.width,
            height: self.height,
            rgb: self
                .rgb
                .iter()
                .zip(&other.rgb)
                .map(|(a, b)| a.abs_diff(*b))
                .collect(),
        }
    }

    pub fn write(&self, path: &Path) {
        let file = std::fs::File::create(path)
            .unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
        let mut encoder = png::Encoder::new(file, self.width as u32, self.height as u32);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().expect("PNG header");
        writer.write_image_data(&self.rgb).expect("PNG data");
    }
}

/// A fresh, empty directory for one test's files, under cargo's scratch directory.
pub fn scratch_dir(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a scratch directory");
    dir
}

/// Runs the program with `args`, failing the test on any validation message (with
/// `--validate`, every message of the layer is a `personviewer: validation …` line).
pub fn run_program(args: &[&str]) -> Output {
    let output = Command::new(BINARY)
        .args(args)
        .output()
        .expect("the personviewer binary runs");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        !stderr.contains("personviewer: validation"),
        "the validation layer reported something for {args:?}:\n{stderr}"
    );
    output
}

/// Runs the program and requires exit status 0.
pub fn run_ok(args: &[&str]) -> Output {
    let output = run_program(args);
    assert!(
        output.status.success(),
        "personviewer {args:?} should succeed, exited {:?}:\n{}",
        output.status.code(),
        String::from_utf8_lossy(&output.stderr)
    );
    output
}
