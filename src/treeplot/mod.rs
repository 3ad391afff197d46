//! Pictures of a recorded ray tree (`prism tree -o tree.svg` or `-o tree.png`).
//!
//! One drawing routine (`layout`) turns a [`Recorder`]'s nodes into a [`Picture`]: a list of
//! plain 2-D items (polylines, dots, text, boxes) over a background. Two writers draw that
//! list: `svg` writes it as SVG text (real dash arrays, one `class` and `data-node` per ray
//! piece, the render embedded as a base64 PNG `<image>`) and `raster` draws it with plotters'
//! `BitMapBackend` onto the same background and encodes a PNG. So both formats show the same
//! picture, item for item.
//!
//! Views: [`View::Camera`] projects the tree through the scene's camera (`Camera::project`)
//! over the rendered image; [`View::Side`], [`View::Top`] and [`View::Front`] are orthographic
//! projections fitted to the tree's points and the scene's finite object bounds, over a plain
//! background, with the objects outlined and a scale bar.

mod layout;
mod legend;
mod ortho;
mod raster;
mod svg;

pub use layout::draw;
pub use svg::base64;

use crate::error::{Error, Result};
use crate::film::write_atomic;
use crate::integrator::Recorder;
use crate::render::{self, RenderOptions};
use crate::scene::Scene;
use crate::spectrum::Mode;
use std::path::Path;

/// An 8-bit sRGB colour.
pub type Rgb = [u8; 3];

/// Where the tree is seen from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    /// Through the scene's camera, over the render.
    Camera,
    /// Orthographic from −x: z to the right, y up.
    Side,
    /// Orthographic from +y: x to the right, z down.
    Top,
    /// Orthographic from +z: x to the right, y up.
    Front,
}

impl View {
    /// Lower-case name, as on the command line.
    pub fn name(self) -> &'static str {
        match self {
            View::Camera => "camera",
            View::Side => "side",
            View::Top => "top",
            View::Front => "front",
        }
    }
}

/// What the items are drawn over.
#[derive(Clone, Debug, PartialEq)]
pub enum Background {
    /// An 8-bit sRGB image, row-major RGB, the picture's size.
    Image(Vec<u8>),
    /// One colour.
    Plain(Rgb),
}

/// Horizontal placement of a text item against its anchor point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    /// The text starts at the point.
    Start,
    /// The text is centred on the point.
    Middle,
}

/// What an item depicts: its SVG `class` and, for rays, the recorder's node index.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tag {
    /// SVG class ("ray refracted", "hit", "blocked", "legend", ...).
    pub class: &'static str,
    /// Node index in `Recorder::nodes`, for the items of one ray.
    pub node: Option<u32>,
}

/// One 2-D drawing item; coordinates are pixels, y down.
#[derive(Clone, Debug, PartialEq)]
pub enum Item {
    /// An open polyline.
    Line {
        /// What it depicts.
        tag: Tag,
        /// Points, in order.
        pts: Vec<(f64, f64)>,
        /// Colour.
        color: Rgb,
        /// Width, pixels.
        width: f64,
        /// Dash length and gap, pixels; solid when `None`.
        dash: Option<(f64, f64)>,
    },
    /// A filled polygon (arrowheads).
    Polygon {
        /// What it depicts.
        tag: Tag,
        /// Corners.
        pts: Vec<(f64, f64)>,
        /// Fill colour.
        fill: Rgb,
    },
    /// A circle, filled or as a ring.
    Circle {
        /// What it depicts.
        tag: Tag,
        /// Centre.
        c: (f64, f64),
        /// Radius, pixels.
        r: f64,
        /// Fill, or none for a ring.
        fill: Option<Rgb>,
        /// Outline colour and width.
        stroke: Option<(Rgb, f64)>,
    },
    /// A rectangle (label and legend boxes).
    Rect {
        /// What it depicts.
        tag: Tag,
        /// Top-left corner.
        at: (f64, f64),
        /// Width and height.
        size: (f64, f64),
        /// Fill colour.
        fill: Rgb,
        /// Fill opacity in [0, 1].
        opacity: f64,
    },
    /// One line of text, vertically centred on its anchor point.
    Text {
        /// What it depicts.
        tag: Tag,
        /// Anchor point.
        at: (f64, f64),
        /// The text.
        text: String,
        /// Font size, pixels.
        size: f64,
        /// Colour.
        color: Rgb,
        /// Horizontal placement.
        anchor: Anchor,
    },
}

/// A finished drawing: size, background and items in painting order.
#[derive(Clone, Debug, PartialEq)]
pub struct Picture {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// What the items are painted over.
    pub background: Background,
    /// Items, back to front.
    pub items: Vec<Item>,
}

impl Picture {
    /// The picture as SVG text.
    pub fn to_svg(&self) -> std::result::Result<String, String> {
        svg::write(self)
    }

    /// The picture as PNG bytes.
    pub fn to_png(&self) -> std::result::Result<Vec<u8>, String> {
        raster::png(self)
    }
}

/// The picture file formats, by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PictureFormat {
    /// SVG text.
    Svg,
    /// PNG raster.
    Png,
}

impl PictureFormat {
    /// The format of `path` by its extension (case-insensitive), if a picture one.
    pub fn from_path(path: &Path) -> Option<Self> {
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "svg" => Some(PictureFormat::Svg),
            "png" => Some(PictureFormat::Png),
            _ => None,
        }
    }
}

/// Draw the recorded tree and write it to `output` (SVG or PNG by extension), atomically.
/// The camera view renders the scene at its (possibly overridden) resolution first.
pub fn write(output: &Path, sc: &Scene, rec: &Recorder, mode: Mode, view: View) -> Result<()> {
    let format = PictureFormat::from_path(output)
        .ok_or_else(|| Error::Usage(format!("--output: {} is not .svg or .png", output.display())))?;
    let (w, h) = (sc.settings.width, sc.settings.height);
    let background = match view {
        View::Camera => {
            let out = render::try_render(
                sc,
                &RenderOptions { threads: None, progress: false, single_rays: false, ..Default::default() },
            )?;
            Background::Image(out.image.to_srgb8())
        }
        _ => Background::Plain(layout::PLAIN_BACKGROUND),
    };
    let pic = draw(sc, rec, mode, view, w, h, background);
    let fail = |msg: String| Error::Write { path: output.to_path_buf(), msg };
    let bytes = match format {
        PictureFormat::Svg => pic.to_svg().map_err(fail)?.into_bytes(),
        PictureFormat::Png => pic.to_png().map_err(fail)?,
    };
    write_atomic(output, &bytes)
}

/// PNG bytes of an RGB8 buffer.
fn encode_png(w: u32, h: u32, rgb: Vec<u8>) -> std::result::Result<Vec<u8>, String> {
    let img = image::RgbImage::from_raw(w, h, rgb).ok_or("tree picture: background size mismatch")?;
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).map_err(|e| format!("tree picture: PNG encoding failed: {e}"))?;
    Ok(out.into_inner())
}
