//! The limb of the rig and skinning tests: two collinear bones along +y inside a capped
//! cylinder, made here (no course data needed).
#![allow(dead_code)] // each test file uses its own subset

use glam::DVec3;

/// The cylinder's radius and length (along y, from 0).
pub const RADIUS: f64 = 0.5;
pub const LENGTH: f64 = 4.0;

/// Two collinear bones along +y inside the cylinder: bone 1 from y = 0.5 to the joint at
/// y = 2 (moves with the root), bone 2 from the joint to y = 3.5 (moves with the joint), with
/// `rows` as the motion (9 channels a row: the root's 6, the joint's 3).
pub fn limb_bvh(rows: &[&str]) -> String {
    let mut text = String::from(
        "HIERARCHY
ROOT Upper
{
  OFFSET 0 0.5 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Lower
  {
    OFFSET 0 1.5 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 1.5 0
    }
  }
}
MOTION
",
    );
    text += &format!("Frames: {}\nFrame Time: 0.1\n", rows.len());
    for row in rows {
        text += row;
        text.push('\n');
    }
    text
}

/// The capped cylinder as OBJ text: `rings` rings of `segments` vertices (ring r at
/// y = r · LENGTH / (rings − 1)), ring after ring, then the two cap centres; quads along the
/// side, triangle fans on the caps, all facing outwards. The vertices numbered (0-based) in
/// `on_bone` are moved onto the bones' axis (h = ∞ there).
pub fn cylinder(rings: usize, segments: usize, on_bone: &[usize]) -> String {
    let mut text = String::new();
    for r in 0..rings {
        let y = r as f64 * LENGTH / (rings - 1) as f64;
        for s in 0..segments {
            let angle = std::f64::consts::TAU * s as f64 / segments as f64;
            let p = if on_bone.contains(&(r * segments + s)) {
                DVec3::new(0.0, y.clamp(0.6, 3.4), 0.0)
            } else {
                DVec3::new(RADIUS * angle.cos(), y, RADIUS * angle.sin())
            };
            text += &format!("v {} {} {}\n", p.x, p.y, p.z);
        }
    }
    let (bottom, top) = (rings * segments + 1, rings * segments + 2);
    text += &format!("v 0 0 0\nv 0 {LENGTH} 0\n");
    let at = |r: usize, s: usize| r * segments + s % segments + 1;
    for r in 0..rings - 1 {
        for s in 0..segments {
            // Counter-clockwise seen from outside: the angle grows from +x towards +z.
            text += &format!(
                "f {} {} {} {}\n",
                at(r, s),
                at(r + 1, s),
                at(r + 1, s + 1),
                at(r, s + 1)
            );
        }
    }
    for s in 0..segments {
        text += &format!("f {bottom} {} {}\n", at(0, s), at(0, s + 1));
        text += &format!("f {top} {} {}\n", at(rings - 1, s + 1), at(rings - 1, s));
    }
    text
}
