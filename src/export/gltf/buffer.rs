//! The binary buffer and the accessors over it: each array of numbers goes in as one
//! bufferView and one accessor, little-endian as glTF stores them.

use super::json::{Accessor, BufferView};

/// accessor component types.
const UNSIGNED_BYTE: u32 = 5121;
const UNSIGNED_SHORT: u32 = 5123;
const UNSIGNED_INT: u32 = 5125;
const FLOAT: u32 = 5126;

/// The binary buffer and the accessors over it, one bufferView each, every view starting on
/// a 4-byte boundary (which serves every component size here: f32, u32, u16, u8, and the
/// 4-byte alignment glTF asks of vertex attributes and matrices).
#[derive(Default)]
pub struct BufferBuilder {
    pub bin: Vec<u8>,
    pub accessors: Vec<Accessor>,
    pub views: Vec<BufferView>,
}

/// A number that can go into the buffer, little-endian as glTF stores it.
pub trait Component: Copy {
    const TYPE: u32;
    /// Bytes a value takes.
    const SIZE: usize;
    /// Writes the value little-endian into `out` (`SIZE` bytes).
    fn put(self, out: &mut [u8]);
}

impl Component for f32 {
    const TYPE: u32 = FLOAT;
    const SIZE: usize = 4;
    fn put(self, out: &mut [u8]) {
        out.copy_from_slice(&self.to_le_bytes());
    }
}
impl Component for u32 {
    const TYPE: u32 = UNSIGNED_INT;
    const SIZE: usize = 4;
    fn put(self, out: &mut [u8]) {
        out.copy_from_slice(&self.to_le_bytes());
    }
}
impl Component for u16 {
    const TYPE: u32 = UNSIGNED_SHORT;
    const SIZE: usize = 2;
    fn put(self, out: &mut [u8]) {
        out.copy_from_slice(&self.to_le_bytes());
    }
}
impl Component for u8 {
    const TYPE: u32 = UNSIGNED_BYTE;
    const SIZE: usize = 1;
    fn put(self, out: &mut [u8]) {
        out[0] = self;
    }
}

/// The accessor type for `n` components per element.
fn element_type(n: usize) -> &'static str {
    match n {
        1 => "SCALAR",
        2 => "VEC2",
        3 => "VEC3",
        4 => "VEC4",
        _ => "MAT4",
    }
}

impl BufferBuilder {
    /// Appends `values` (`width` components per element) as a new bufferView and accessor;
    /// returns the accessor's index. `bounds`: write min/max (required for POSITION and for
    /// animation inputs), taken from the values as stored.
    pub fn push<T: Component + Into<f64>>(
        &mut self,
        values: &[T],
        width: usize,
        target: Option<u32>,
        bounds: bool,
    ) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let start = self.bin.len();
        // The bytes are laid out first, then each value written into its own (one pass the
        // compiler can vectorise, not a growing vector's check per value).
        self.bin.resize(start + values.len() * T::SIZE, 0);
        for (out, &x) in self.bin[start..].chunks_exact_mut(T::SIZE).zip(values) {
            x.put(out);
        }
        let (min, max) = if bounds {
            let (min, max) = min_max(values, width);
            (Some(min), Some(max))
        } else {
            (None, None)
        };
        self.views.push(BufferView {
            buffer: 0,
            byte_offset: start,
            byte_length: self.bin.len() - start,
            byte_stride: None,
            target,
        });
        self.accessors.push(Accessor {
            buffer_view: self.views.len() - 1,
            byte_offset: None,
            component_type: T::TYPE,
            count: values.len() / width,
            kind: element_type(width),
            min,
            max,
        });
        self.accessors.len() - 1
    }

    /// [`BufferBuilder::push`] for the vertices of several primitives: one bufferView (with
    /// its byteStride, as glTF asks of a view that several vertex accessors share) and one
    /// accessor for each run of elements in `ranges`; returns their indices. A single run
    /// over every element is [`BufferBuilder::push`] itself.
    pub fn push_ranges<T: Component + Into<f64>>(
        &mut self,
        values: &[T],
        width: usize,
        target: Option<u32>,
        bounds: bool,
        ranges: &[std::ops::Range<usize>],
    ) -> Vec<usize> {
        if let [only] = ranges {
            if only.start == 0 && only.end * width == values.len() {
                return vec![self.push(values, width, target, bounds)];
            }
        }
        let whole = self.push(values, width, target, false);
        let view = self.accessors[whole].buffer_view;
        self.accessors.pop();
        self.views[view].byte_stride = Some(width * T::SIZE);
        ranges
            .iter()
            .map(|range| {
                let slice = &values[range.start * width..range.end * width];
                let (min, max) = if bounds {
                    let (min, max) = min_max(slice, width);
                    (Some(min), Some(max))
                } else {
                    (None, None)
                };
                self.accessors.push(Accessor {
                    buffer_view: view,
                    byte_offset: (range.start > 0).then_some(range.start * width * T::SIZE),
                    component_type: T::TYPE,
                    count: range.len(),
                    kind: element_type(width),
                    min,
                    max,
                });
                self.accessors.len() - 1
            })
            .collect()
    }

    /// Bytes as a bufferView of their own (an image); returns the view's index.
    pub fn push_bytes(&mut self, bytes: &[u8]) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let start = self.bin.len();
        self.bin.extend_from_slice(bytes);
        self.views.push(BufferView {
            buffer: 0,
            byte_offset: start,
            byte_length: bytes.len(),
            byte_stride: None,
            target: None,
        });
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        self.views.len() - 1
    }
}

/// Each component's least and greatest value over `values` (`width` components an element),
/// as stored: the `min` and `max` of an accessor.
fn min_max<T: Component + Into<f64>>(values: &[T], width: usize) -> (Vec<f64>, Vec<f64>) {
    let mut min = vec![f64::INFINITY; width];
    let mut max = vec![f64::NEG_INFINITY; width];
    for element in values.chunks_exact(width) {
        for (c, &x) in element.iter().enumerate() {
            let x: f64 = x.into();
            min[c] = min[c].min(x);
            max[c] = max[c].max(x);
        }
    }
    (min, max)
}
