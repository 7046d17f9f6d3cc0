//! The FMUs' icons, drawn from the model: an SVG of the wrist at a tilted pose, its points
//! computed by the model's kinematics (attachment points, joint centre, `R = Rx(phi1)·Ry(phi2)`
//! of paper eq. 1), rendered to PNG by resvg (a well-kept SVG renderer, used without its text
//! and raster-image features; one drawing gives both `icon.svg` and `icon.png`).
//!
//! The plant shows the wrist; the controller a block with the reference wave going in and the
//! three valve commands coming out; the closed loop the wrist with the controller on top and
//! the feedback arrow around them.

use super::Result;
use nalgebra::Vector3;
use pneumatic_robot::declaration::variables::{Causality, ModelDeclaration};
use pneumatic_robot::physics::kinematics::{Attachments, Rotation};
use pneumatic_robot::physics::PlantParameters;
use std::fmt::Write;

/// Side of the PNG icons, pixels.
pub const ICON_PIXELS: u32 = 256;

/// The drawing's coordinate system: 0..SIZE in both directions, y down.
const SIZE: f64 = 200.0;

/// Muscle colours, 1 to 3 (the page of `cargo xtask animate` colours by pressure; the icon
/// tells the three apart).
const MUSCLE_COLOURS: [&str; 3] = ["#d8342b", "#f0a020", "#3b6fd8"];

/// The pose the wrist is drawn at, rad: tilted enough to read as a movable plate.
const ICON_POSE: [f64; 2] = [0.22, -0.18];

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IconKind {
    Plant,
    Controller,
    ClosedLoop,
}

impl IconKind {
    /// From the declaration: the plant takes the valve commands `mdot[i]` as inputs, the
    /// closed loop computes them and shows the plate's angles, the controller has no angles.
    pub fn of(decl: &ModelDeclaration) -> Self {
        let has = |name: &str, causality: Causality| decl.by_name(name).is_some_and(|v| v.causality == causality);
        match (has("mdot[1]", Causality::Input), has("phi[1]", Causality::Output)) {
            (true, _) => Self::Plant,
            (false, true) => Self::ClosedLoop,
            (false, false) => Self::Controller,
        }
    }
}

/// Elevation of the view, rad: from above enough to see the plate's face.
const ELEVATION: f64 = 0.45;

/// Horizontal distances are drawn this many times larger than heights: the wrist is nearly
/// three times as tall as it is wide, and at icon size the plate and the muscles' spread would
/// vanish otherwise.
const WIDTH_EXAGGERATION: f64 = 2.0;

/// A point of the base frame (system 1, m) on the drawing: an oblique view from the front
/// right and above, `scale` drawing units per metre of height, the base centre at (`x0`, `y0`).
fn project(p: &Vector3<f64>, scale: f64, x0: f64, y0: f64) -> (f64, f64) {
    let (sa, ca) = 35f64.to_radians().sin_cos();
    let across = WIDTH_EXAGGERATION * (p.x * ca - p.y * sa);
    let depth = WIDTH_EXAGGERATION * (p.x * sa + p.y * ca);
    (
        x0 + scale * across,
        y0 - scale * (p.z * ELEVATION.cos() + depth * ELEVATION.sin()),
    )
}

/// The wrist at [`ICON_POSE`]: base disc, post, the three muscles, the potentiometers and the
/// tilted top plate, as SVG elements.
fn wrist(params: &PlantParameters, scale: f64, x0: f64, y0: f64) -> String {
    let g = &params.geometry;
    let at = Attachments::new(g);
    let rot = Rotation::new(ICON_POSE);
    let p = |v: &Vector3<f64>| project(v, scale, x0, y0);
    let top: Vec<Vector3<f64>> = at.top.iter().map(|d| at.joint_centre + rot.rotate(d)).collect();
    let mut s = String::new();
    // The base disc as an ellipse: a circle seen from the elevation.
    let radius = 1.5 * g.r_base.max(g.r_top);
    let (cx, cy) = p(&Vector3::zeros());
    let _ = write!(
        s,
        r##"<ellipse cx="{cx:.1}" cy="{cy:.1}" rx="{:.1}" ry="{:.1}" fill="#9aa3ad" stroke="#4a515a" stroke-width="2"/>"##,
        scale * radius * WIDTH_EXAGGERATION,
        scale * radius * WIDTH_EXAGGERATION * ELEVATION.sin()
    );
    let (jx, jy) = p(&at.joint_centre);
    let _ = write!(
        s,
        r##"<line x1="{cx:.1}" y1="{cy:.1}" x2="{jx:.1}" y2="{jy:.1}" stroke="#4a515a" stroke-width="5"/>"##
    );
    for (j, (base, t)) in g.sensor_base.iter().zip(&g.sensor_top).enumerate() {
        let (bx, by) = p(&Vector3::from(*base));
        let (tx, ty) = p(&(at.joint_centre + rot.rotate(&Vector3::from(*t))));
        let colour = ["#22a04b", "#7a4a12"][j];
        let _ = write!(
            s,
            r##"<line x1="{bx:.1}" y1="{by:.1}" x2="{tx:.1}" y2="{ty:.1}" stroke="{colour}" stroke-width="2.5"/>"##
        );
    }
    for (i, (a, d)) in at.base.iter().zip(&top).enumerate() {
        let (ax, ay) = p(a);
        let (dx, dy) = p(d);
        let _ = write!(
            s,
            r##"<line x1="{ax:.1}" y1="{ay:.1}" x2="{dx:.1}" y2="{dy:.1}" stroke="{}" stroke-width="10" stroke-linecap="round"/>"##,
            MUSCLE_COLOURS[i]
        );
    }
    let corners: Vec<String> = top
        .iter()
        .map(|d| {
            let (x, y) = p(d);
            format!("{x:.1},{y:.1}")
        })
        .collect();
    let _ = write!(
        s,
        r##"<polygon points="{}" fill="#5f86a8" fill-opacity="0.9" stroke="#27303a" stroke-width="2.5" stroke-linejoin="round"/>"##,
        corners.join(" ")
    );
    let _ = write!(s, r##"<circle cx="{jx:.1}" cy="{jy:.1}" r="4.5" fill="#27303a"/>"##);
    s
}

/// The controller block: a reference wave going in, the three valve commands coming out in
/// the muscles' colours, and a Kalman observer's bell curve inside, at (`x`, `y`) with width `w`.
fn controller_block(x: f64, y: f64, w: f64) -> String {
    let h = 0.62 * w;
    let mut s = format!(
        r##"<rect x="{x:.1}" y="{y:.1}" width="{w:.1}" height="{h:.1}" rx="{:.1}" fill="#eef4ee" stroke="#2f6b3a" stroke-width="4"/>"##,
        0.1 * w
    );
    // Reference wave into the block.
    let mut wave = String::new();
    for k in 0..=24 {
        let u = k as f64 / 24.0;
        let (px, py) = (
            x - 0.42 * w + 0.36 * w * u,
            y + 0.5 * h - 0.16 * h * (2.0 * std::f64::consts::PI * u).sin(),
        );
        let _ = write!(wave, "{}{px:.1},{py:.1}", if k == 0 { "M" } else { " L" });
    }
    let _ = write!(
        s,
        r##"<path d="{wave}" fill="none" stroke="#27303a" stroke-width="3"/>"##
    );
    // Bell curve inside.
    let mut bell = String::new();
    for k in 0..=24 {
        let u = k as f64 / 24.0 * 2.0 - 1.0;
        let (px, py) = (
            x + 0.5 * w + 0.32 * w * u,
            y + 0.78 * h - 0.52 * h * (-4.0 * u * u).exp(),
        );
        let _ = write!(bell, "{}{px:.1},{py:.1}", if k == 0 { "M" } else { " L" });
    }
    let _ = write!(
        s,
        r##"<path d="{bell}" fill="none" stroke="#2f6b3a" stroke-width="3.5"/>"##
    );
    for (i, colour) in MUSCLE_COLOURS.iter().enumerate() {
        let yy = y + h * (0.25 + 0.25 * i as f64);
        let _ = write!(
            s,
            r##"<line x1="{:.1}" y1="{yy:.1}" x2="{:.1}" y2="{yy:.1}" stroke="{colour}" stroke-width="6" stroke-linecap="round"/><path d="M{:.1},{:.1} L{:.1},{yy:.1} L{:.1},{:.1} Z" fill="{colour}"/>"##,
            x + w + 2.0,
            x + w + 0.26 * w,
            x + w + 0.26 * w,
            yy - 0.07 * w,
            x + w + 0.4 * w,
            x + w + 0.26 * w,
            yy + 0.07 * w,
        );
    }
    s
}

/// The icon of `kind` as an SVG document (the geometry of `params`).
pub fn icon_svg(kind: IconKind, params: &PlantParameters) -> String {
    let frame = match kind {
        IconKind::Plant => "#5f86a8",
        IconKind::Controller => "#2f6b3a",
        IconKind::ClosedLoop => "#7b3fa0",
    };
    let body = match kind {
        IconKind::Plant => wrist(params, 400.0, 100.0, 158.0),
        IconKind::Controller => controller_block(55.0, 62.0, 90.0),
        IconKind::ClosedLoop => {
            // The feedback arrow around the wrist (sensors to controller, commands back).
            let arrow = r##"<path d="M40,150 C8,110 8,60 52,36" fill="none" stroke="#7b3fa0" stroke-width="6"/><path d="M46,24 L66,33 L50,48 Z" fill="#7b3fa0"/>"##;
            format!(
                "{arrow}{}{}",
                controller_block(78.0, 14.0, 52.0),
                wrist(params, 320.0, 120.0, 165.0)
            )
        }
    };
    format!(
        r##"<svg xmlns="http://www.w3.org/2000/svg" width="{SIZE}" height="{SIZE}" viewBox="0 0 {SIZE} {SIZE}"><rect x="3" y="3" width="194" height="194" rx="18" fill="#ffffff" stroke="{frame}" stroke-width="6"/>{body}</svg>"##
    )
}

/// `svg` rendered to a PNG of [`ICON_PIXELS`] square.
pub fn render_png(svg: &str) -> Result<Vec<u8>> {
    let tree = resvg::usvg::Tree::from_str(
        svg,
        &resvg::usvg::Options::default(),
        &resvg::usvg::Resolvers::default(),
    )
    .map_err(|e| format!("the icon's SVG does not parse: {e}"))?;
    let mut pixmap = resvg::tiny_skia::Pixmap::new(ICON_PIXELS, ICON_PIXELS).ok_or("cannot allocate the icon")?;
    let scale = ICON_PIXELS as f32 / SIZE as f32;
    resvg::render(
        &tree,
        resvg::tiny_skia::Transform::from_scale(scale, scale),
        &mut pixmap.as_mut(),
    );
    pixmap.encode_png().map_err(|e| format!("cannot encode the icon: {e}"))
}

/// The icon of an FMU's declaration: (SVG text, PNG bytes), with the model's default geometry
/// (the FMUs' start values).
pub fn icon(decl: &ModelDeclaration) -> Result<(String, Vec<u8>)> {
    let svg = icon_svg(IconKind::of(decl), &PlantParameters::default());
    let png = render_png(&svg)?;
    Ok((svg, png))
}

#[cfg(test)]
mod tests {
    use super::*;
    use pneumatic_robot::models::all_declarations;

    fn pixels(png: &[u8]) -> resvg::tiny_skia::Pixmap {
        resvg::tiny_skia::Pixmap::decode_png(png).unwrap()
    }

    fn count_colour(p: &resvg::tiny_skia::Pixmap, rgb: [u8; 3]) -> usize {
        p.pixels()
            .iter()
            .filter(|c| {
                let c = c.demultiply();
                (c.red() as i32 - rgb[0] as i32).abs() < 8
                    && (c.green() as i32 - rgb[1] as i32).abs() < 8
                    && (c.blue() as i32 - rgb[2] as i32).abs() < 8
            })
            .count()
    }

    #[test]
    fn each_model_has_its_own_icon_with_the_muscles() {
        let mut kinds = Vec::new();
        let mut images = Vec::new();
        for decl in all_declarations() {
            let (svg, png) = icon(decl).unwrap();
            assert!(svg.starts_with("<svg"));
            let p = pixels(&png);
            assert_eq!((p.width(), p.height()), (ICON_PIXELS, ICON_PIXELS));
            // The three muscles' colours (or the controller's three commands) are drawn.
            for rgb in [[0xd8, 0x34, 0x2b], [0xf0, 0xa0, 0x20], [0x3b, 0x6f, 0xd8]] {
                assert!(
                    count_colour(&p, rgb) > 100,
                    "{}: colour {rgb:?}",
                    decl.info.model_identifier
                );
            }
            kinds.push(IconKind::of(decl));
            images.push(png);
        }
        kinds.sort_by_key(|k| *k as u8);
        assert_eq!(kinds, [IconKind::Plant, IconKind::Controller, IconKind::ClosedLoop]);
        for a in 0..images.len() {
            for b in a + 1..images.len() {
                assert_ne!(images[a], images[b]);
            }
        }
    }
}
