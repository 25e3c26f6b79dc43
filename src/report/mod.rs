//! Results a person can look at: a self-contained HTML viewer ([`html`]) and a
//! software-rendered PNG preview ([`preview_png`]) of a run, both from a plain [`Scene`].
//!
//! - [`Scene`] (serde) holds the tet mesh, its boundary, and every later stage as an
//!   `Option` (a stage that did not run is shown as "not run", never faked). Build it with
//!   [`Scene::from_tet_mesh`] and the `with_*` helpers, which derive the boundary (and, on
//!   demand, boundary faces by part, part statistics and faces between parts) from the mesh.
//! - [`html`] returns one HTML file with everything inline (WebGL 2 viewer written for this
//!   crate, data as base64 typed arrays): orbit/zoom/pan (mouse, wheel, touch), surface by part
//!   with a legend and per-part toggles, exploded view, guards, skeleton, candidates, an axis
//!   clipping plane revealing interior tets by part, the selected part's ball map sliced by the
//!   same plane, and the run's numbers in a side panel. Without WebGL it says so visibly.
//! - [`preview_png`] rasterizes the boundary in software (z-buffer, supersampling) with guard
//!   markers and a legend; the bytes are deterministic.
//! - [`colors`] is the palette both share: colour `i` is part `i`.
//!
//! Both functions take plain data and return bytes; they never read or write files (the caller
//! writes them with [`crate::io::atomic`]). Costs are given in [`html`](mod@html) and
//! [`png`](mod@png): both are O(T log T + F + output) for T tets and F boundary triangles.

pub mod camera;
pub mod colors;
pub mod html;
pub mod png;
pub mod scene;

pub use html::html;
pub use png::{preview_image, preview_png, Image, PreviewOptions};
pub use scene::{
    InterfaceFace, PartStats, Scene, SceneBallMap, SceneGuard, ScenePartition, SceneSkeleton,
    SummaryRow, UpAxis, ViewHints,
};
