//! The textured look (issue 24): a character's solid figure drawn with its materials — base
//! colour factor times the base colour texture (sRGB, with its sampler and mip chain), OPAQUE,
//! MASK with its cutoff, BLEND over what is drawn — in `--render` pictures and in the window,
//! and `--look plain` / the key `M` for the course's figure. The split figure of
//! tests/character_check (legs OPAQUE with a 4×4 red and blue checker over a front planar
//! projection, the body MASK green, the head BLEND blue at half alpha) is drawn at rest, and
//! each front-facing vertex, projected with the program's own camera, is looked up in the
//! picture: its texel's colour, lit as the plain figure is lit at that pixel. Every picture is
//! drawn under the validation layer, which must say nothing.

mod character_check;
mod common;
mod picture;
mod xvfb;

use std::path::Path;

use character_check::{bounds, figure_mesh, planar_uv, write_split_figure, Layout, FIGURE_BVH};
use common::TempDir;
use glam::{Vec3, Vec4Swizzles};
use personviewer::app::headless::initial_camera;
use personviewer::app::pose::Poser;
use personviewer::app::scene::{load_scene, Reporter};
use personviewer::render::figure::Geometry;
use personviewer::render::looks::{Alpha, LookDesc, MaterialDesc, Part};
use personviewer::render::offscreen::HeadlessRenderer;
use personviewer::render::pass::DrawParams;
use personviewer::render::shader_interface::PushConstants;
use personviewer::render::textures::{Filter, SamplerDesc, TexelImage, Wrap};
use personviewer::render::DrawMode;
use personviewer::skinning::Vertex;
use picture::{run_ok, Picture};

const SIZE: (u32, u32) = (400, 600);

fn to_linear(c: f64) -> f64 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

fn to_srgb(c: f64) -> f64 {
    if c <= 0.0031308 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// What the textured shader writes for a plain pixel of grey `plain` and a linear colour
/// `colour` (factor × texel): the plain light in linear light, times the colour, in sRGB.
fn lit(plain: u8, colour: f64) -> f64 {
    255.0 * to_srgb(to_linear(f64::from(plain) / 255.0) * colour)
}

/// The split figure's rest vertices of piece `piece` that face the camera squarely, as the
/// pixel each lands on and its texture coordinate (the generator's own planar projection).
fn front_vertices(glb: &Path, piece: usize) -> Vec<((usize, usize), [f32; 2])> {
    let scene = load_scene(glb, Path::new(FIGURE_BVH), &Reporter { quiet: true })
        .expect("the split figure loads");
    let poser = Poser::new(&scene);
    let camera = initial_camera(&scene, &poser, SIZE);
    let vp = camera.view_projection(SIZE.0, SIZE.1);
    let (min, max) = bounds(&figure_mesh().positions);
    let primitive = &scene.character.as_ref().unwrap().primitives[piece];
    let mut found = Vec::new();
    for v in primitive.vertices.start as usize..primitive.vertices.end as usize {
        let p = scene.mesh.positions[v];
        let to_eye = (camera.eye - p).normalize();
        if scene.rest_normals[v].dot(to_eye) < 0.8 {
            continue;
        }
        let clip = vp * p.as_vec3().extend(1.0);
        let ndc: Vec3 = clip.xyz() / clip.w;
        let x = ((ndc.x + 1.0) / 2.0 * SIZE.0 as f32) as usize;
        let y = ((ndc.y + 1.0) / 2.0 * SIZE.1 as f32) as usize;
        if x < SIZE.0 as usize && y < SIZE.1 as usize {
            found.push(((x, y), planar_uv(p, min, max)));
        }
    }
    assert!(
        found.len() > 40,
        "piece {piece} has front-facing vertices to look at ({} found)",
        found.len()
    );
    found
}

/// The picture `args` draw of `glb` at rest, under the validation layer.
fn render(dir: &Path, glb: &Path, name: &str, extra: &[&str]) -> Picture {
    let out = dir.join(name);
    let size = format!("{}x{}", SIZE.0, SIZE.1);
    let mut args = vec![
        glb.to_str().unwrap(),
        FIGURE_BVH,
        "--render",
        out.to_str().unwrap(),
        "--size",
        &size,
        "--samples",
        "1",
        "--validate",
        "--quiet",
    ];
    args.extend_from_slice(extra);
    run_ok(&args);
    Picture::read(&out)
}

/// The share of `points` for which `holds` is true of the pixel and its 8 neighbours alike
/// (a vertex on the edge of a cell or of the silhouette is not counted against the look).
fn share(
    points: &[((usize, usize), [f32; 2])],
    holds: impl Fn([u8; 3], [f32; 2]) -> bool,
    picture: &Picture,
) -> f64 {
    let count = points
        .iter()
        .filter(|&&((x, y), uv)| {
            let x = x.clamp(1, picture.width - 2);
            let y = y.clamp(1, picture.height - 2);
            (0..9).all(|k| holds(picture.pixel(x + k % 3 - 1, y + k / 3 - 1), uv))
        })
        .count();
    count as f64 / points.len() as f64
}

/// The checker cell of a texture coordinate, when it lies well inside one (a fifth of a cell
/// from its sides): red for an even x + y, blue for an odd.
fn cell_is_red(uv: [f32; 2]) -> Option<bool> {
    let (cu, cv) = (uv[0] * 4.0, uv[1] * 4.0);
    let inside = |c: f32| (0.2..0.8).contains(&c.fract()) && (0.0..4.0).contains(&c);
    (inside(cu) && inside(cv)).then(|| (cu as usize + cv as usize).is_multiple_of(2))
}

/// The texels land where the UVs say, in the colour factor × texel lit as the plain figure:
/// red cells (factor 1, 0.9, 0.8 times red) keep the plain light in red and nothing in green
/// and blue; blue cells 0.8 of it in linear light in blue.
#[test]
fn texels_land_where_the_uvs_say_lit_as_the_plain_figure() {
    let dir = TempDir::new("textured-look-texels");
    let (glb, _) = write_split_figure(&dir.0, "split", Layout::default());
    let textured = render(&dir.0, &glb, "textured.png", &[]);
    let plain = render(&dir.0, &glb, "plain.png", &["--look", "plain"]);
    assert!(
        plain
            .rgb
            .chunks_exact(3)
            .all(|p| p[0] == p[1] && p[1] == p[2]),
        "--look plain draws the course's grey figure, no colour anywhere"
    );
    let legs: Vec<_> = front_vertices(&glb, 0)
        .into_iter()
        .filter(|&(_, uv)| cell_is_red(uv).is_some())
        .collect();
    assert!(
        legs.len() > 30,
        "leg vertices inside checker cells: {}",
        legs.len()
    );
    let matches = share(
        &legs,
        |[r, g, b], uv| {
            let red = cell_is_red(uv).unwrap();
            if red {
                r > 2 * b.max(g) && r > 40
            } else {
                b > 2 * r.max(g) && b > 40
            }
        },
        &textured,
    );
    assert!(
        matches > 0.9,
        "the checker's cells at their UVs: {:.0} % of {} leg vertices show their cell's colour \
         (a texture turned upside down or sideways shows about half)",
        100.0 * matches,
        legs.len()
    );
    // The exact shade: the plain picture's light at the same pixel, in linear light, times
    // the factor and the texel, encoded again (within 2 of 255 for rounding).
    let mut worst: f64 = 0.0;
    for &((x, y), uv) in &legs {
        let (t, p) = (textured.pixel(x, y), plain.pixel(x, y)[0]);
        if p < 20 {
            continue;
        }
        let expected = if cell_is_red(uv).unwrap() {
            [lit(p, 1.0), 0.0, 0.0]
        } else {
            [0.0, 0.0, lit(p, 0.8)]
        };
        for c in 0..3 {
            worst = worst.max((f64::from(t[c]) - expected[c]).abs());
        }
    }
    assert!(
        worst <= 3.0,
        "a texel lit as the plain figure at that pixel: off by up to {worst} of 255"
    );
}

/// MASK: the body's factor alpha is 0.8; at a cutoff of 0.4 it is drawn, green, at 0.9 not at
/// all. BLEND: the head, blue at half alpha, over the black background: half of its lit colour.
#[test]
fn mask_cuts_at_its_cutoff_and_blend_lets_half_through() {
    let dir = TempDir::new("textured-look-alpha");
    let (glb, _) = write_split_figure(&dir.0, "split", Layout::default());
    let textured = render(&dir.0, &glb, "textured.png", &[]);
    let plain = render(&dir.0, &glb, "plain.png", &["--look", "plain"]);
    let body = front_vertices(&glb, 1);
    let green = |[r, g, b]: [u8; 3], _: [f32; 2]| g > r && g > b && g > 30;
    let drawn = share(&body, green, &textured);
    assert!(
        drawn > 0.9,
        "MASK above its cutoff is drawn in its colour: {:.0} % of the body's vertices green",
        100.0 * drawn
    );
    let cut_dir = TempDir::new("textured-look-cut");
    let layout = Layout {
        mask_cutoff: 0.9,
        ..Layout::default()
    };
    let (cut, _) = write_split_figure(&cut_dir.0, "split", layout);
    let masked = render(&cut_dir.0, &cut, "masked.png", &[]);
    let still = share(&body, green, &masked);
    assert!(
        still < 0.02,
        "MASK below its cutoff is not drawn: {:.0} % of the body's vertices still green",
        100.0 * still
    );
    // Said on stderr, naming the material and --look plain; nothing said when all is drawn.
    let said = |glb: &Path, name: &str| {
        let out = cut_dir.0.join(name);
        let args = [
            glb.to_str().unwrap(),
            FIGURE_BVH,
            "--render",
            out.to_str().unwrap(),
        ];
        String::from_utf8_lossy(&run_ok(&[&args[..], &["--size", "40x60"]].concat()).stderr)
            .into_owned()
    };
    let cut_said = said(&cut, "cut-small.png");
    assert!(
        cut_said.contains("draws nothing of 1 of the 3 primitives") && cut_said.contains("--look plain"),
        "the body's material draws nothing below its cutoff: the program should say so and name --look plain:\n{cut_said}"
    );
    let drawn_said = said(&glb, "drawn-small.png");
    assert!(
        !drawn_said.contains("draws nothing"),
        "every primitive is drawn: nothing to say of it:\n{drawn_said}"
    );
    // The head: src alpha 0.5 over black. Blue: half of the plain light (factor 1); red
    // and green: half of it times 0.5 in linear light.
    let head = front_vertices(&glb, 2);
    let mut worst: f64 = 0.0;
    for &((x, y), _) in &head {
        let (t, p) = (textured.pixel(x, y), plain.pixel(x, y)[0]);
        if p < 20 {
            continue;
        }
        let expected = [0.5 * lit(p, 0.5), 0.5 * lit(p, 0.5), 0.5 * lit(p, 1.0)];
        for c in 0..3 {
            worst = worst.max((f64::from(t[c]) - expected[c]).abs());
        }
    }
    assert!(
        worst <= 3.0,
        "BLEND at alpha 0.5 over black: half of the lit colour, off by up to {worst} of 255"
    );
}

/// A 16×16 picture of `geometry` at `positions` with `look`, drawn by the renderer itself
/// under the validation layer, clip space as the world (identity matrix; y down the
/// picture), every normal towards the light at the eye (0, 0, −10), so every pixel is fully
/// lit; and the textures' mip levels.
fn draw_in_clip_space(
    look: &LookDesc,
    geometry: &Geometry<'_>,
    positions: &[[f32; 3]],
) -> (Vec<u32>, Vec<u8>) {
    let mut renderer = HeadlessRenderer::new(true, (16, 16), 1, geometry, Some(look))
        .expect("a renderer with a textured look");
    let params = DrawParams {
        mode: DrawMode::Solid,
        push: PushConstants {
            mvp: glam::Mat4::IDENTITY.to_cols_array_2d(),
            light_position: [0.0, 0.0, -10.0, 1.0],
            ambient: [0.12, 0.12, 0.12, 1.0],
            diffuse: [0.88, 0.88, 0.88, 1.0],
        },
        highlight: None,
        textured: true,
    };
    let rgba = renderer
        .render(&params, |out| {
            for (v, &position) in out.iter_mut().zip(positions) {
                *v = Vertex {
                    position,
                    normal: [0.0, 0.0, -1.0],
                };
            }
        })
        .expect("the look is drawn");
    (renderer.texture_levels().to_vec(), rgba)
}

/// An untextured material of `colour`.
fn flat(colour: [f32; 4], alpha: Alpha, double_sided: bool) -> MaterialDesc {
    MaterialDesc {
        base_colour: colour,
        texture: None,
        alpha,
        double_sided,
    }
}

/// Back faces are culled unless the material is double-sided; the front is counter-clockwise
/// as seen in the picture (glTF's winding, the picture upright).
#[test]
fn single_sided_materials_cull_their_back_faces() {
    // Counter-clockwise on the picture (y down): top left, bottom left, top right, large
    // enough to cover it.
    let front = Geometry {
        vertex_count: 3,
        bone_count: 0,
        triangles: &[[0, 1, 2]],
        edges: &[[0, 1]],
    };
    let back = Geometry {
        triangles: &[[0, 2, 1]],
        ..front
    };
    let positions = [[-1.0, -1.0, 0.5], [-1.0, 3.0, 0.5], [3.0, -1.0, 0.5]];
    let look = |double_sided| LookDesc {
        uvs: vec![[0.0, 0.0]; 3],
        materials: vec![flat([1.0, 0.0, 0.0, 1.0], Alpha::Opaque, double_sided)],
        parts: vec![Part {
            triangles: 0..1,
            material: 0,
            centre: [0.0; 3],
        }],
        ..LookDesc::default()
    };
    let red = |rgba: &[u8]| rgba.chunks_exact(4).filter(|p| p[0] > 200).count();
    let (_, single_front) = draw_in_clip_space(&look(false), &front, &positions);
    let (_, single_back) = draw_in_clip_space(&look(false), &back, &positions);
    let (_, double_back) = draw_in_clip_space(&look(true), &back, &positions);
    assert_eq!(red(&single_front), 256, "a front face fills the picture");
    assert_eq!(
        red(&single_back),
        0,
        "a back face of a single-sided material is culled"
    );
    assert_eq!(
        red(&double_back),
        256,
        "a double-sided material draws its back faces"
    );
}

/// BLEND runs are drawn after the opaque ones, farthest first: a near red and a far blue
/// square at alpha 0.5 over black give red 0.5 and blue 0.25 (the far one first), whichever
/// order the runs are listed in.
#[test]
fn blended_runs_are_drawn_far_to_near() {
    let squares = Geometry {
        vertex_count: 8,
        bone_count: 0,
        triangles: &[[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]],
        edges: &[[0, 1]],
    };
    let square = |z: f32| {
        [
            [-1.0, -1.0, z],
            [-1.0, 1.0, z],
            [1.0, 1.0, z],
            [1.0, -1.0, z],
        ]
    };
    let positions: Vec<[f32; 3]> = [square(0.2), square(0.8)].concat();
    for near_first in [true, false] {
        let (near, far) = (
            Part {
                triangles: 0..2,
                material: 0,
                centre: [0.0, 0.0, 0.2],
            },
            Part {
                triangles: 2..4,
                material: 1,
                centre: [0.0, 0.0, 0.8],
            },
        );
        let look = LookDesc {
            uvs: vec![[0.0, 0.0]; 8],
            materials: vec![
                flat([1.0, 0.0, 0.0, 0.5], Alpha::Blend, true),
                flat([0.0, 0.0, 1.0, 0.5], Alpha::Blend, true),
            ],
            parts: if near_first {
                vec![near, far]
            } else {
                vec![far, near]
            },
            ..LookDesc::default()
        };
        let (_, rgba) = draw_in_clip_space(&look, &squares, &positions);
        assert!(
            rgba.chunks_exact(4)
                .all(|p| p[0].abs_diff(128) <= 3 && p[2].abs_diff(64) <= 3 && p[1] == 0),
            "far blue first, near red over it (listed near first: {near_first}): {:?}",
            &rgba[..4]
        );
    }
}

/// The texture's mip chain and its sampler, through the renderer itself: a 64×64 checker of
/// single red and blue texels on a square filling a 16×16 picture (four texels a pixel).
/// Sampled at level 0 only (glTF's NEAREST) every pixel is one texel, red or blue; with the
/// mip chain (NEAREST_MIPMAP_NEAREST) every pixel reads level 2, where 4×4 texels are
/// averaged in linear light: purple, sRGB 188 in red and blue.
#[test]
fn the_mip_chain_averages_a_minified_texture_and_level_zero_does_not() {
    let mut rgba = Vec::new();
    for y in 0..64 {
        for x in 0..64 {
            rgba.extend(if (x + y) % 2 == 0 {
                [255, 0, 0, 255]
            } else {
                [0, 0, 255, 255]
            });
        }
    }
    let image = TexelImage {
        width: 64,
        height: 64,
        rgba,
    };
    let sampler = |mipmap| SamplerDesc {
        mag: Filter::Nearest,
        min: Filter::Nearest,
        mipmap,
        wrap_u: Wrap::Repeat,
        wrap_v: Wrap::Repeat,
    };
    let square = Geometry {
        vertex_count: 4,
        bone_count: 0,
        triangles: &[[0, 1, 2], [0, 2, 3]],
        edges: &[[0, 1]],
    };
    let corners = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];
    let positions = corners.map(|[x, y]| [x, y, 0.5]);
    let picture = |mipmap| {
        let look = LookDesc {
            uvs: corners
                .map(|[x, y]: [f32; 2]| [(x + 1.0) / 2.0, (y + 1.0) / 2.0])
                .to_vec(),
            images: vec![image.clone()],
            samplers: vec![sampler(mipmap)],
            materials: vec![MaterialDesc {
                base_colour: [1.0; 4],
                texture: Some((0, 0)),
                alpha: Alpha::Opaque,
                double_sided: true,
            }],
            parts: vec![Part {
                triangles: 0..2,
                material: 0,
                centre: [0.0; 3],
            }],
        };
        let (levels, rgba) = draw_in_clip_space(&look, &square, &positions);
        assert_eq!(levels, [7], "64×64 has 7 levels down to 1×1");
        rgba
    };
    let level_zero = picture(None);
    assert!(
        level_zero.chunks_exact(4).all(|p| {
            let pure = |c: u8| !(3..=252).contains(&c);
            pure(p[0]) && pure(p[2]) && p[1] < 3 && (p[0] > 252) != (p[2] > 252)
        }),
        "level 0 only: every pixel is one texel, pure red or pure blue"
    );
    let mipmapped = picture(Some(Filter::Nearest));
    assert!(
        mipmapped
            .chunks_exact(4)
            .all(|p| p[0].abs_diff(188) <= 3 && p[2].abs_diff(188) <= 3 && p[1] < 3),
        "from the mip chain: every pixel is the average of red and blue in linear light, \
         188 in sRGB: {:?}",
        &mipmapped[..16]
    );
    assert!(
        !personviewer::render::core::validation_error_reported(),
        "the validation layer reported an error (stderr has it)"
    );
}

/// The window: a character starts textured in the solid figure (the title says so), `M`
/// turns it plain (grey, no colour left) and back, and `m` (a new pass) keeps it textured,
/// under the validation layer.
#[test]
fn m_turns_the_look_plain_and_back_in_the_window() {
    let display = xvfb::Display::start();
    let dir = TempDir::new("textured-look-window");
    let (glb, _) = write_split_figure(&dir.0, "split", Layout::default());
    let size = "320x480";
    let viewer = xvfb::Viewer::start(
        &display,
        &[
            glb.to_str().unwrap(),
            FIGURE_BVH,
            "--mode",
            "solid",
            "--size",
            size,
        ],
    );
    viewer.title_with("solid textured");
    let coloured = |p: &Picture| {
        p.rgb
            .chunks_exact(3)
            .filter(|c| c[0].abs_diff(c[1]) > 30 || c[1].abs_diff(c[2]) > 30)
            .count()
    };
    let textured = viewer.settled();
    assert!(
        coloured(&textured) > 1000,
        "textured: the checker, the green body and the blue head ({} coloured pixels)",
        coloured(&textured)
    );
    viewer.key("M", 1);
    viewer.title_with("solid plain");
    let plain = viewer.settled();
    assert_eq!(coloured(&plain), 0, "M: the plain grey figure");
    assert!(plain.lit_count() > 1000, "the plain figure is drawn");
    viewer.key("M", 1);
    viewer.title_with("solid textured");
    let again = viewer.settled();
    assert_eq!(again, textured, "M again: the textured look as before");
    // A new sample count makes a new pass and its textured pipelines; the looks' sets stay.
    viewer.key("m", 1);
    viewer.title_with("4× msaa");
    let multisampled = viewer.settled();
    assert!(
        coloured(&multisampled) > 1000,
        "textured with 4× multisampling too ({} coloured pixels)",
        coloured(&multisampled)
    );
    viewer.quit_cleanly();
}

/// A mesh without materials has no look to turn on: the same picture whatever `--look` says.
#[test]
fn an_obj_looks_the_same_with_either_look() {
    let dir = TempDir::new("textured-look-obj");
    let obj = Path::new(picture::FIGURE_MESH);
    let a = render(&dir.0, obj, "a.png", &[]);
    let b = render(&dir.0, obj, "b.png", &["--look", "plain"]);
    assert_eq!(a, b, "an OBJ is drawn plain either way");
}

/// The views of §11 colour the plain figure: a weights picture of a character is the same
/// whatever `--look` says.
#[test]
fn the_weight_view_colours_the_plain_figure() {
    let dir = TempDir::new("textured-look-views");
    let (glb, _) = write_split_figure(&dir.0, "split", Layout::default());
    let weights = ["--show", "weights", "--bone", "3"];
    let a = render(&dir.0, &glb, "a.png", &weights);
    let b = render(
        &dir.0,
        &glb,
        "b.png",
        &[&weights[..], &["--look", "plain"]].concat(),
    );
    assert_eq!(
        a, b,
        "--show weights draws over the plain look, textured or not"
    );
}

/// An image that does not decode (here the checker's compressed data zeroed) is left out of
/// the look with one line on stderr; the picture is still drawn, its material in its colour
/// factor alone (the legs' 1, 0.9, 0.8: no pure red or blue left).
#[test]
fn an_image_that_does_not_decode_is_left_out_with_a_line() {
    let dir = TempDir::new("textured-look-broken-image");
    let (glb, _) = write_split_figure(&dir.0, "split", Layout::default());
    let mut bytes = std::fs::read(&glb).unwrap();
    let at = bytes
        .windows(4)
        .position(|w| w == b"IDAT")
        .expect("the checker's data chunk");
    for b in &mut bytes[at + 4..at + 12] {
        *b = 0;
    }
    std::fs::write(&glb, &bytes).unwrap();
    let out = dir.0.join("broken.png");
    let output = picture::run_ok(&[
        glb.to_str().unwrap(),
        FIGURE_BVH,
        "--render",
        out.to_str().unwrap(),
        "--size",
        "200x300",
        "--validate",
    ]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    let said: Vec<&str> = stderr
        .lines()
        .filter(|l| l.contains("left out of the textured look"))
        .collect();
    assert_eq!(said.len(), 1, "one line for the broken image:\n{stderr}");
    assert!(
        said[0]
            .starts_with("personviewer: left out of the textured look: image 0 \"checker\" (PNG"),
        "the line names the image and why: {}",
        said[0]
    );
    let picture = Picture::read(&out);
    assert!(picture.lit_count() > 1000, "the figure is drawn");
    assert!(
        !picture
            .rgb
            .chunks_exact(3)
            .any(|p| (p[0] > 60 && p[1] < 10) || (p[2] > 60 && p[0] < 10 && p[1] < 10)),
        "no checker texel drawn"
    );
}
