//! The program: the command line ([`cli`]) turned into one action, the scene loaded and rigged
//! ([`scene`]), and each action run — the viewer window ([`viewer`]), offscreen pictures
//! ([`headless`]), the posed mesh ([`pose_out`]) and the §5 files. [`pose`] turns a frame
//! into the vertices the renderer draws; [`camera`] frames the figure (§6). In: the user's
//! arguments and keys; out: windows, pictures and files.

pub mod camera;
pub mod cli;
pub mod headless;
pub mod pose;
pub mod pose_out;
pub mod scene;
pub mod viewer;
