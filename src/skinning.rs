//! Smooth skinning (SPEC §7): deforms the rest-pose positions and normals for one motion frame
//! and writes them straight into the renderer's per-frame vertex slice. Free of Vulkan.

/// The three deformations of §6/§7.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SkinMethod {
    /// `b`: linear blend skinning.
    Linear,
    /// `B`: combined linear and spherical (Kavan & Žára 2005).
    Spherical,
    /// `D`: dual quaternion skinning (Kavan et al. 2007).
    DualQuaternion,
}

impl SkinMethod {
    pub fn name(self) -> &'static str {
        match self {
            SkinMethod::Linear => "linear",
            SkinMethod::Spherical => "spherical",
            SkinMethod::DualQuaternion => "dq",
        }
    }
}
