//! What leaves the program as files, last in the flow: the rigged figure in, files out.
//! [`outputs`]: the seven files of spec §5 (meshout.obj, motionout.bvh and the rig's S, C, h,
//! L and W), each written atomically; [`gltf`]: the rigged, animated figure as glTF 2.0
//! (spec §12). Both read the model and the rig and use the readers' text forms
//! ([`crate::io`]); nothing here is read back by an earlier stage.

pub mod gltf;
pub mod outputs;
