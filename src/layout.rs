//! Paper layout: where the working raster lands on the page ([`Layout`]).

use crate::Error;
use crate::output::plot::PlotterFrame;
use crate::profile::{Paper, Profile};
use kurbo::{Affine, Rect, Size, Vec2};
use std::fmt;
use std::str::FromStr;

/// The margin used unless one is asked for, in millimetres.
pub const DEFAULT_MARGIN_MM: f64 = 10.0;

/// How far the drawing keeps inside a plottable area's limits, mm: two
/// HP-GL units, so that rounding to a plotter's grid never lands a point on
/// the limit itself (where a crop, vpype's for one, would cut a line).
pub const PLOTTABLE_INSET_MM: f64 = 0.05;

/// The long side of the `image` page, mm (its short side follows the
/// photo's aspect). 256 mm is one millimetre per working pixel at the
/// default resolution of 256 px.
pub const IMAGE_PAGE_LONG_SIDE_MM: f64 = 256.0;

/// A sheet of paper, or the image frame; written `a4`, `WxHmm`, `image`
/// and so on in presets and metadata.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum PageSize {
    /// ISO A3, 297 × 420 mm.
    A3,
    /// ISO A4, 210 × 297 mm.
    A4,
    /// ISO A5, 148 × 210 mm.
    A5,
    /// US Letter, 8.5 × 11 in (215.9 × 279.4 mm).
    Letter,
    /// US Tabloid, 11 × 17 in (279.4 × 431.8 mm).
    Tabloid,
    /// A sheet of any size, as written (`300x200mm`).
    Custom {
        /// Sheet width, mm.
        width_mm: f64,
        /// Sheet height, mm.
        height_mm: f64,
    },
    /// The photo's frame: its aspect, the long side 256 mm.
    Image,
}

impl PageSize {
    /// The sheet's width and height in millimetres, as named (ISO and US
    /// sizes portrait, custom ones as written); `None` for [`PageSize::Image`].
    pub fn sheet_mm(self) -> Option<(f64, f64)> {
        match self {
            PageSize::A3 => Some((297.0, 420.0)),
            PageSize::A4 => Some((210.0, 297.0)),
            PageSize::A5 => Some((148.0, 210.0)),
            PageSize::Letter => Some((215.9, 279.4)),
            PageSize::Tabloid => Some((279.4, 431.8)),
            PageSize::Custom {
                width_mm,
                height_mm,
            } => Some((width_mm, height_mm)),
            PageSize::Image => None,
        }
    }
}

const PAGE_SIZE_FORMS: &str = "a4, a3, a5, letter, tabloid, WxHmm (such as 300x200mm) or image";

impl FromStr for PageSize {
    type Err = Error;

    /// Parses `a4`, `a3`, `a5`, `letter`, `tabloid`, `WxHmm` or `image`, in
    /// any case.
    fn from_str(s: &str) -> Result<Self, Error> {
        let lower = s.trim().to_ascii_lowercase();
        let named = match lower.as_str() {
            "a3" => Some(PageSize::A3),
            "a4" => Some(PageSize::A4),
            "a5" => Some(PageSize::A5),
            "letter" => Some(PageSize::Letter),
            "tabloid" => Some(PageSize::Tabloid),
            "image" => Some(PageSize::Image),
            _ => None,
        };
        named
            .or_else(|| custom_size(&lower))
            .ok_or_else(|| Error::usage(format!("unknown page size '{s}': use {PAGE_SIZE_FORMS}")))
    }
}

/// `WxHmm` with both sides positive and finite.
fn custom_size(s: &str) -> Option<PageSize> {
    let (w, h) = s.strip_suffix("mm")?.split_once('x')?;
    let side = |v: &str| {
        v.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite() && *v > 0.0)
    };
    Some(PageSize::Custom {
        width_mm: side(w)?,
        height_mm: side(h)?,
    })
}

impl TryFrom<String> for PageSize {
    type Error = Error;

    fn try_from(s: String) -> Result<Self, Error> {
        s.parse()
    }
}

impl From<PageSize> for String {
    fn from(page: PageSize) -> Self {
        page.to_string()
    }
}

impl fmt::Display for PageSize {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PageSize::A3 => f.write_str("a3"),
            PageSize::A4 => f.write_str("a4"),
            PageSize::A5 => f.write_str("a5"),
            PageSize::Letter => f.write_str("letter"),
            PageSize::Tabloid => f.write_str("tabloid"),
            PageSize::Custom {
                width_mm,
                height_mm,
            } => write!(f, "{width_mm}x{height_mm}mm"),
            PageSize::Image => f.write_str("image"),
        }
    }
}

/// Which way round the sheet lies; written `portrait`, `landscape` or
/// `auto` in presets and metadata.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum Orientation {
    /// Taller than wide.
    Portrait,
    /// Wider than tall.
    Landscape,
    /// The orientation of the image (portrait for a square image).
    #[default]
    Auto,
}

impl TryFrom<String> for Orientation {
    type Error = Error;

    fn try_from(s: String) -> Result<Self, Error> {
        s.parse()
    }
}

impl From<Orientation> for String {
    fn from(o: Orientation) -> Self {
        o.to_string()
    }
}

impl FromStr for Orientation {
    type Err = Error;

    /// Parses `portrait`, `landscape` or `auto`, in any case.
    fn from_str(s: &str) -> Result<Self, Error> {
        match s.trim().to_ascii_lowercase().as_str() {
            "portrait" => Ok(Orientation::Portrait),
            "landscape" => Ok(Orientation::Landscape),
            "auto" => Ok(Orientation::Auto),
            _ => Err(Error::usage(format!(
                "unknown orientation '{s}': use portrait, landscape or auto"
            ))),
        }
    }
}

impl fmt::Display for Orientation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Orientation::Portrait => "portrait",
            Orientation::Landscape => "landscape",
            Orientation::Auto => "auto",
        })
    }
}

/// A page and where the working raster sits on it.
///
/// The optimiser works in pixels of its working raster; the plotter draws
/// in millimetres on a sheet. A layout fits the raster inside the page's
/// margins, as large as it goes with its aspect kept, and centres it. Its
/// [`frame`](Layout::frame) maps working pixels to page millimetres, and
/// [`pen_width_px`](Layout::pen_width_px) gives the pen's width in working
/// pixels, so the optimiser scores the line that will really be drawn.
///
/// With a plotter, the drawing must also stay inside the paper's plottable
/// area: [`fit_within`](Layout::fit_within) fits it inside the intersection
/// of the margins and every plotter's plottable area, centred there.
///
/// The `image` page is the photo's frame: its aspect, the long side 256 mm
/// whatever the working resolution, no margin. The resolution is a
/// computation setting; the page, the drawing's size and the pens in mm
/// never depend on it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Layout {
    width_mm: f64,
    height_mm: f64,
    /// Page millimetres per working pixel.
    scale: f64,
    /// Where the raster's top-left corner lands on the page, in mm.
    offset: Vec2,
    /// Where the drawing must stay, page mm: inside the margins and the
    /// plottable areas (the whole page for the `image` page).
    room: Rect,
}

impl Layout {
    /// Fits a working raster of `image_w_px` × `image_h_px` pixels on `page`
    /// turned to `orientation`, inside margins of `margin_mm` on every side:
    /// the largest scale that fits, centred on the page. The `image` page
    /// takes the raster's aspect; see [`Layout::fit_within`].
    pub fn fit(
        image_w_px: u32,
        image_h_px: u32,
        page: PageSize,
        orientation: Orientation,
        margin_mm: f64,
    ) -> Result<Layout, Error> {
        Self::fit_within(
            (image_w_px, image_h_px),
            (image_w_px, image_h_px),
            page,
            orientation,
            margin_mm,
            &[],
        )
    }

    /// Fits a working raster of `raster` pixels (width, height), made from
    /// a photo of `photo` pixels, on `page` turned to `orientation`: the
    /// largest scale that fits inside the margins of `margin_mm` and inside
    /// the plottable area of every one of `plotters` (a profile and the
    /// paper the page lies on), centred inside that intersection.
    ///
    /// Orientation turns every sheet, custom ones included: a `300x200mm`
    /// sheet in portrait is 200 mm wide. The `image` page is the photo's
    /// aspect with its long side 256 mm; it ignores the
    /// orientation, the margin and the plotters (a plotter that cannot reach
    /// it refuses it when writing).
    ///
    /// Fails if the margin is negative or not finite, or leaves no room.
    pub fn fit_within(
        raster: (u32, u32),
        photo: (u32, u32),
        page: PageSize,
        orientation: Orientation,
        margin_mm: f64,
        plotters: &[(&Profile, &Paper)],
    ) -> Result<Layout, Error> {
        let (image_w_px, image_h_px) = raster;
        if image_w_px == 0 || image_h_px == 0 || photo.0 == 0 || photo.1 == 0 {
            return Err(Error::runtime(format!(
                "cannot lay out an empty {image_w_px}×{image_h_px} px raster: the image has no pixels"
            )));
        }
        let (w_px, h_px) = (f64::from(image_w_px), f64::from(image_h_px));
        let Some((sheet_w, sheet_h)) = page.sheet_mm() else {
            let (pw, ph) = (f64::from(photo.0), f64::from(photo.1));
            let long = pw.max(ph);
            let (width_mm, height_mm) = (
                IMAGE_PAGE_LONG_SIDE_MM * pw / long,
                IMAGE_PAGE_LONG_SIDE_MM * ph / long,
            );
            let room = Rect::new(0.0, 0.0, width_mm, height_mm);
            return Ok(Self::centred(width_mm, height_mm, room, w_px, h_px));
        };
        if !(margin_mm.is_finite() && margin_mm >= 0.0) {
            return Err(Error::usage(format!(
                "margin {margin_mm} mm is invalid: use a margin of 0 mm or more"
            )));
        }
        let landscape = match orientation {
            Orientation::Portrait => false,
            Orientation::Landscape => true,
            Orientation::Auto => w_px > h_px,
        };
        let (short, long) = (sheet_w.min(sheet_h), sheet_w.max(sheet_h));
        let (width_mm, height_mm) = if landscape {
            (long, short)
        } else {
            (short, long)
        };
        let margins = Rect::new(
            margin_mm,
            margin_mm,
            width_mm - margin_mm,
            height_mm - margin_mm,
        );
        if margins.width() <= 0.0 || margins.height() <= 0.0 {
            return Err(Error::usage(format!(
                "a margin of {margin_mm} mm leaves no room on a {width_mm} × {height_mm} mm page: \
                 use a margin below {} mm",
                short / 2.0
            )));
        }
        let mut room = margins;
        for (profile, paper) in plotters {
            let area = PlotterFrame::new(profile, paper, Size::new(width_mm, height_mm))
                .plottable_mm(paper);
            room = room.intersect(area.inset(-PLOTTABLE_INSET_MM));
            if room.width() <= 0.0 || room.height() <= 0.0 {
                return Err(Error::usage(format!(
                    "on a {width_mm} × {height_mm} mm page, a margin of {margin_mm} mm and the \
                     plottable area of {} paper {} (x {:.1} to {:.1} mm, y {:.1} to {:.1} mm) \
                     leave no room: use a smaller margin or a page that fits the paper",
                    profile.name, paper.name, area.x0, area.x1, area.y0, area.y1
                )));
            }
        }
        Ok(Self::centred(width_mm, height_mm, room, w_px, h_px))
    }

    /// A `w_px` × `h_px` raster as large as it goes inside `room`, centred
    /// there, on a `width_mm` × `height_mm` page.
    fn centred(width_mm: f64, height_mm: f64, room: Rect, w_px: f64, h_px: f64) -> Layout {
        let scale = (room.width() / w_px).min(room.height() / h_px);
        let offset = room.center().to_vec2() - Vec2::new(scale * w_px, scale * h_px) / 2.0;
        Layout {
            width_mm,
            height_mm,
            scale,
            offset,
            room,
        }
    }

    /// Where the drawing must stay, page mm: inside the margins and every
    /// plotter's plottable area.
    pub fn room(&self) -> Rect {
        self.room
    }

    /// This layout shrunk about the room's centre just enough that `bounds`
    /// (page mm, drawn with this layout) lie inside the room, or `None` when
    /// they already do. Smoothed curves can bulge a fraction of a pixel past
    /// the raster's frame; where a plotter cannot reach that, the drawing is
    /// made that much smaller rather than refused or clipped.
    pub fn shrunk_to_hold(&self, bounds: Rect) -> Option<Layout> {
        let (r, c) = (self.room, self.room.center());
        let eps = 1e-9;
        if bounds.x0 >= r.x0 - eps
            && bounds.y0 >= r.y0 - eps
            && bounds.x1 <= r.x1 + eps
            && bounds.y1 <= r.y1 + eps
        {
            return None;
        }
        // The largest factor f ≤ 1 with c + f·(b − c) inside the room on
        // every side; a little under it, so that rounding stays inside.
        let limit = |room_side: f64, bound: f64, centre: f64| {
            let reach = bound - centre;
            let room = room_side - centre;
            if reach * room > 0.0 && reach.abs() > room.abs() {
                room / reach
            } else {
                1.0
            }
        };
        let f = [
            limit(r.x0, bounds.x0, c.x),
            limit(r.x1, bounds.x1, c.x),
            limit(r.y0, bounds.y0, c.y),
            limit(r.y1, bounds.y1, c.y),
        ]
        .into_iter()
        .fold(1.0, f64::min)
            * (1.0 - 1e-9);
        Some(Layout {
            scale: self.scale * f,
            offset: c.to_vec2() + (self.offset - c.to_vec2()) * f,
            ..*self
        })
    }

    /// The page's width in millimetres.
    pub fn width_mm(&self) -> f64 {
        self.width_mm
    }

    /// The page's height in millimetres.
    pub fn height_mm(&self) -> f64 {
        self.height_mm
    }

    /// Maps working pixels (y down) to page millimetres (y down).
    pub fn frame(&self) -> Affine {
        Affine::translate(self.offset) * Affine::scale(self.scale)
    }

    /// Page millimetres per working pixel.
    pub fn mm_per_px(&self) -> f64 {
        self.scale
    }

    /// A pen of `width_mm` as a width in working pixels.
    pub fn pen_width_px(&self, width_mm: f64) -> f64 {
        width_mm / self.scale
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kurbo::{Point, Rect};

    fn drawing_area(layout: &Layout, w_px: u32, h_px: u32) -> Rect {
        layout
            .frame()
            .transform_rect_bbox(Rect::new(0.0, 0.0, w_px.into(), h_px.into()))
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9
    }

    /// Inside the margins, touching them on the tight side, aspect kept,
    /// centred.
    fn check_fit(layout: &Layout, w_px: u32, h_px: u32, margin: f64) {
        let area = drawing_area(layout, w_px, h_px);
        assert!(
            area.x0 >= margin - 1e-9 && area.y0 >= margin - 1e-9,
            "{area:?}"
        );
        assert!(area.x1 <= layout.width_mm() - margin + 1e-9, "{area:?}");
        assert!(area.y1 <= layout.height_mm() - margin + 1e-9, "{area:?}");
        let touches_sides = close(area.x0, margin);
        let touches_top = close(area.y0, margin);
        assert!(
            touches_sides || touches_top,
            "not as large as it goes: {area:?}"
        );
        assert!(close(
            area.width() / area.height(),
            f64::from(w_px) / f64::from(h_px)
        ));
        assert!(close(area.x0, layout.width_mm() - area.x1), "{area:?}");
        assert!(close(area.y0, layout.height_mm() - area.y1), "{area:?}");
        assert!(close(area.width(), layout.mm_per_px() * f64::from(w_px)));
    }

    #[test]
    fn a4_portrait_fits_inside_the_margins() {
        let layout = Layout::fit(200, 250, PageSize::A4, Orientation::Portrait, 10.0).unwrap();
        assert_eq!((layout.width_mm(), layout.height_mm()), (210.0, 297.0));
        check_fit(&layout, 200, 250, 10.0);
        // Width-bound: 190 mm over 200 px, 237.5 mm tall, centred.
        assert!(close(layout.mm_per_px(), 0.95));
        let corner = layout.frame() * Point::ZERO;
        assert!(
            close(corner.x, 10.0) && close(corner.y, 29.75),
            "{corner:?}"
        );
    }

    #[test]
    fn a4_landscape_fits_inside_the_margins() {
        let layout = Layout::fit(256, 256, PageSize::A4, Orientation::Landscape, 10.0).unwrap();
        assert_eq!((layout.width_mm(), layout.height_mm()), (297.0, 210.0));
        check_fit(&layout, 256, 256, 10.0);
        // Height-bound: 190 mm over 256 px.
        assert!(close(layout.mm_per_px(), 190.0 / 256.0));
    }

    #[test]
    fn custom_sizes_fit_and_turn() {
        let page: PageSize = "300x200mm".parse().unwrap();
        let layout = Layout::fit(640, 480, page, Orientation::Landscape, 15.0).unwrap();
        assert_eq!((layout.width_mm(), layout.height_mm()), (300.0, 200.0));
        check_fit(&layout, 640, 480, 15.0);
        let layout = Layout::fit(640, 480, page, Orientation::Portrait, 15.0).unwrap();
        assert_eq!((layout.width_mm(), layout.height_mm()), (200.0, 300.0));
        check_fit(&layout, 640, 480, 15.0);
    }

    #[test]
    fn auto_follows_the_image() {
        let wide = Layout::fit(400, 300, PageSize::A3, Orientation::Auto, 10.0).unwrap();
        assert_eq!((wide.width_mm(), wide.height_mm()), (420.0, 297.0));
        let tall = Layout::fit(300, 400, PageSize::A3, Orientation::Auto, 10.0).unwrap();
        assert_eq!((tall.width_mm(), tall.height_mm()), (297.0, 420.0));
        let square = Layout::fit(300, 300, PageSize::Letter, Orientation::Auto, 0.0).unwrap();
        assert_eq!((square.width_mm(), square.height_mm()), (215.9, 279.4));
        check_fit(&square, 300, 300, 0.0);
    }

    #[test]
    fn the_image_page_is_the_image_frame() {
        let layout = Layout::fit(256, 192, PageSize::Image, Orientation::Portrait, 10.0).unwrap();
        assert_eq!(layout.mm_per_px(), 1.0);
        assert_eq!((layout.width_mm(), layout.height_mm()), (256.0, 192.0));
        assert_eq!(layout.frame(), Affine::scale(1.0));
    }

    /// The resolution is a computation setting: the `image` page is the
    /// photo's aspect at 256 mm on its long side, and the drawing fills it,
    /// at any working resolution.
    #[test]
    fn the_image_page_does_not_depend_on_the_resolution() {
        let photo = (451, 300);
        for resolution in [64, 256, 1000, 1024, 4096] {
            let raster = crate::target::working_size(photo.0, photo.1, resolution);
            let layout =
                Layout::fit_within(raster, photo, PageSize::Image, Orientation::Auto, 10.0, &[])
                    .unwrap();
            assert_eq!(layout.width_mm(), 256.0, "{resolution}");
            assert!(
                close(layout.height_mm(), 256.0 * 300.0 / 451.0),
                "{resolution}"
            );
            let area = drawing_area(&layout, raster.0, raster.1);
            // The raster's rounded aspect leaves at most half a pixel free.
            let slack = layout.mm_per_px() / 2.0 + 1e-9;
            assert!(area.x0 >= -1e-9 && area.x1 <= 256.0 + 1e-9, "{area:?}");
            assert!(
                area.width() >= 256.0 - 2.0 * slack,
                "{resolution}: {area:?}"
            );
            assert!(
                area.height() >= layout.height_mm() - 2.0 * slack,
                "{resolution}: {area:?}"
            );
        }
    }

    /// With a plotter, the drawing stays inside both the margins and the
    /// plottable area, as large as the intersection allows, centred there.
    #[test]
    fn plotters_keep_the_drawing_inside_their_plottable_area() {
        let hp = Profile::builtin("hp7475a").unwrap();
        let a4 = hp.paper("a4").unwrap();
        let grbl = Profile::builtin("grbl-pen").unwrap();
        let bed = grbl.paper("bed").unwrap();
        for (raster, orientation) in [
            ((256, 256), Orientation::Auto),
            ((256, 192), Orientation::Auto),
            ((192, 256), Orientation::Auto),
            ((256, 64), Orientation::Portrait),
            ((64, 256), Orientation::Landscape),
        ] {
            for plotters in [vec![(&hp, a4)], vec![(&hp, a4), (&grbl, bed)]] {
                let layout =
                    Layout::fit_within(raster, raster, PageSize::A4, orientation, 10.0, &plotters)
                        .unwrap();
                let area = drawing_area(&layout, raster.0, raster.1);
                let page = Size::new(layout.width_mm(), layout.height_mm());
                let mut room = Rect::new(10.0, 10.0, page.width - 10.0, page.height - 10.0);
                for (profile, paper) in &plotters {
                    let area = PlotterFrame::new(profile, paper, page).plottable_mm(paper);
                    room = room.intersect(area.inset(-PLOTTABLE_INSET_MM));
                }
                let eps = 1e-9;
                assert!(
                    area.x0 >= room.x0 - eps
                        && area.y0 >= room.y0 - eps
                        && area.x1 <= room.x1 + eps
                        && area.y1 <= room.y1 + eps,
                    "{raster:?}: {area:?} outside {room:?}"
                );
                assert!(
                    close(area.width(), room.width()) || close(area.height(), room.height()),
                    "{raster:?}: not as large as it goes: {area:?} in {room:?}"
                );
                assert!(close(area.center().x, room.center().x), "{area:?} {room:?}");
                assert!(close(area.center().y, room.center().y), "{area:?} {room:?}");
            }
        }
        // hp7475a's A4 area reaches 284.7 mm from the left and starts 13.9 mm
        // from the top, inside the 10 mm margins on those sides: a square
        // drawing on landscape A4 is 206 − 13.9 − 10 mm tall, not 190.
        let layout = Layout::fit_within(
            (256, 256),
            (256, 256),
            PageSize::A4,
            Orientation::Landscape,
            10.0,
            &[(&hp, a4)],
        )
        .unwrap();
        let top = 206.0 - 7721.0 * 0.02488 + PLOTTABLE_INSET_MM;
        assert!(
            close(layout.mm_per_px() * 256.0, 200.0 - top),
            "{}",
            layout.mm_per_px() * 256.0
        );
    }

    /// A drawing that bulges past the room is shrunk about the room's
    /// centre until it fits, touching it; one inside is left alone.
    #[test]
    fn a_bulging_drawing_is_shrunk_into_the_room() {
        let layout = Layout::fit(100, 100, PageSize::A4, Orientation::Portrait, 10.0).unwrap();
        let room = layout.room();
        assert_eq!(room, Rect::new(10.0, 10.0, 200.0, 287.0));
        let drawn = drawing_area(&layout, 100, 100);
        assert_eq!(layout.shrunk_to_hold(drawn), None);
        let bulging = Rect::new(drawn.x0 - 0.5, drawn.y0, drawn.x1, drawn.y1 + 0.2);
        let shrunk = layout.shrunk_to_hold(bulging).unwrap();
        let f = shrunk.mm_per_px() / layout.mm_per_px();
        assert!(f < 1.0 && f > 0.99, "{f}");
        let c = room.center();
        let moved = Rect::new(
            c.x + f * (bulging.x0 - c.x),
            c.y + f * (bulging.y0 - c.y),
            c.x + f * (bulging.x1 - c.x),
            c.y + f * (bulging.y1 - c.y),
        );
        assert!(moved.x0 >= room.x0 && moved.x1 <= room.x1, "{moved:?}");
        assert!(moved.y0 >= room.y0 && moved.y1 <= room.y1, "{moved:?}");
        assert!(
            close(moved.x0, room.x0) || (moved.x0 - room.x0).abs() < 1e-6,
            "{moved:?}"
        );
        // The frame moves the same way.
        let corner = shrunk.frame() * kurbo::Point::ZERO;
        let old = layout.frame() * kurbo::Point::ZERO;
        assert!((corner.x - (c.x + f * (old.x - c.x))).abs() < 1e-9);
    }

    #[test]
    fn margins_and_plottable_area_that_leave_no_room_are_refused() {
        let hp = Profile::builtin("hp7475a").unwrap();
        let a4 = hp.paper("a4").unwrap();
        let page = PageSize::Custom {
            width_mm: 700.0,
            height_mm: 500.0,
        };
        // The A4 paper's area lies within 206 mm of the page's top; a 240 mm
        // margin leaves none of it.
        let err = Layout::fit_within(
            (100, 100),
            (100, 100),
            page,
            Orientation::Landscape,
            240.0,
            &[(&hp, a4)],
        )
        .unwrap_err();
        assert_eq!(err.kind, crate::ErrorKind::Usage);
        assert!(
            err.message.contains("plottable area of hp7475a paper a4"),
            "{}",
            err.message
        );
        assert!(err.message.contains("leave no room"), "{}", err.message);
    }

    #[test]
    fn pen_width_in_pixels_matches_the_frame() {
        let layout = Layout::fit(256, 256, PageSize::A4, Orientation::Portrait, 10.0).unwrap();
        let px = layout.pen_width_px(0.3);
        let drawn = layout.frame() * Point::new(px, 0.0) - layout.frame() * Point::ZERO;
        assert!(close(drawn.x, 0.3));
    }

    #[test]
    fn margins_that_leave_no_room_are_refused() {
        let err = Layout::fit(100, 100, PageSize::A5, Orientation::Portrait, 74.0).unwrap_err();
        assert_eq!(err.kind, crate::ErrorKind::Usage);
        assert!(err.message.contains("leaves no room"), "{}", err.message);
        assert!(err.message.contains("below 74 mm"), "{}", err.message);
        for bad in [-1.0, f64::NAN, f64::INFINITY] {
            let err = Layout::fit(100, 100, PageSize::A4, Orientation::Auto, bad).unwrap_err();
            assert_eq!(err.kind, crate::ErrorKind::Usage);
        }
        assert!(Layout::fit(0, 100, PageSize::A4, Orientation::Auto, 10.0).is_err());
    }

    #[test]
    fn page_sizes_parse_in_any_case_and_print_back() {
        for (text, page) in [
            ("a4", PageSize::A4),
            ("A3", PageSize::A3),
            (" a5 ", PageSize::A5),
            ("Letter", PageSize::Letter),
            ("TABLOID", PageSize::Tabloid),
            ("image", PageSize::Image),
            (
                "300x200mm",
                PageSize::Custom {
                    width_mm: 300.0,
                    height_mm: 200.0,
                },
            ),
            (
                "210.5X99MM",
                PageSize::Custom {
                    width_mm: 210.5,
                    height_mm: 99.0,
                },
            ),
        ] {
            assert_eq!(text.parse::<PageSize>().unwrap(), page, "{text}");
            assert_eq!(page.to_string().parse::<PageSize>().unwrap(), page);
        }
        for bad in [
            "a6", "300x200", "300x0mm", "-3x4mm", "x200mm", "infx3mm", "",
        ] {
            let err = bad.parse::<PageSize>().unwrap_err();
            assert_eq!(err.kind, crate::ErrorKind::Usage);
            assert!(err.message.contains(PAGE_SIZE_FORMS), "{}", err.message);
        }
    }

    #[test]
    fn orientations_parse_in_any_case_and_print_back() {
        for o in [
            Orientation::Portrait,
            Orientation::Landscape,
            Orientation::Auto,
        ] {
            assert_eq!(o.to_string().parse::<Orientation>().unwrap(), o);
            assert_eq!(
                o.to_string().to_uppercase().parse::<Orientation>().unwrap(),
                o
            );
        }
        let err = "sideways".parse::<Orientation>().unwrap_err();
        assert!(err.message.contains("portrait, landscape or auto"));
    }
}
