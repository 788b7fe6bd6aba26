//! PNG figures for reports: a map area with the street graph, the hazard overlay, routes and
//! markers, finished with a title, a legend, a scale bar and the data attribution.

use crate::base::{BaseLayer, add_polyline, round_stroke};
use crate::hazard::{HazardLayer, ramp};
use crate::mercator::{MercRect, View, project};
use crate::palette;
use crate::text::{draw_text, text_width};
use crate::tile::encode_png;
use shyway_core::{BBox, LonLat};
use tiny_skia::{
    Color, FillRule, LineCap, Paint, PathBuilder, Pixmap, Rect, Stroke, StrokeDash, Transform,
};

/// Size and texts of a figure.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureOptions {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Title, top left.
    pub title: Option<String>,
    /// The attribution line, bottom right (required by the ODbL for OSM data).
    pub attribution: String,
    /// Free margin around the area of interest, pixels.
    pub pad_px: f64,
}

impl Default for FigureOptions {
    fn default() -> Self {
        FigureOptions {
            width: 1200,
            height: 900,
            title: None,
            attribution: "Map data © OpenStreetMap contributors, ODbL 1.0".into(),
            pad_px: 40.0,
        }
    }
}

/// How a legend entry is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Swatch {
    /// A line sample.
    Line {
        /// Colour.
        color: Color,
        /// Width, pixels.
        width: f32,
        /// Dashed.
        dashed: bool,
    },
    /// A filled circle.
    Disc(Color),
    /// A filled square.
    Patch(Color),
    /// The value ramp of edge shading.
    Ramp,
}

/// One legend row.
#[derive(Debug, Clone, PartialEq)]
pub struct LegendItem {
    /// The sample.
    pub swatch: Swatch,
    /// Its text.
    pub label: String,
}

impl LegendItem {
    /// A row.
    pub fn new(swatch: Swatch, label: impl Into<String>) -> Self {
        LegendItem {
            swatch,
            label: label.into(),
        }
    }
}

fn background() -> Color {
    palette::map_background()
}
fn ink() -> Color {
    palette::ink()
}

/// A figure being drawn.
#[derive(Debug)]
pub struct Figure {
    pixmap: Pixmap,
    view: View,
    opts: FigureOptions,
    legend: Vec<LegendItem>,
    notes: Vec<String>,
    /// Pixels of lines and markers the legend should not cover.
    keep_clear: Vec<(f32, f32)>,
}

impl Figure {
    /// A blank map of `area` (fitted, aspect kept) on the map background.
    pub fn new(area: BBox, opts: FigureOptions) -> Self {
        let width = opts.width.clamp(64, 8192);
        let height = opts.height.clamp(64, 8192);
        let mut pixmap = Pixmap::new(width, height).expect("size within limits");
        pixmap.fill(background());
        let view = View::fit(MercRect::from_bbox(area), width, height, opts.pad_px);
        Figure {
            pixmap,
            view,
            opts,
            legend: Vec::new(),
            notes: Vec::new(),
            keep_clear: Vec::new(),
        }
    }

    /// The pixel view of the map.
    pub fn view(&self) -> &View {
        &self.view
    }

    /// Draws the street graph.
    pub fn draw_base(&mut self, base: &BaseLayer) -> usize {
        base.render(&mut self.pixmap, &self.view)
    }

    /// Draws the hazard overlay and adds its legend rows.
    pub fn draw_hazard(&mut self, hazard: &HazardLayer) {
        hazard.render(&mut self.pixmap, &self.view);
        let op = hazard.style.opacity;
        let seen = |c: Color| {
            let m = |a: f32, b: f32| ((a * op + b * (1.0 - op)) * 255.0) as u8;
            Color::from_rgba8(
                m(c.red(), background().red()),
                m(c.green(), background().green()),
                m(c.blue(), background().blue()),
                255,
            )
        };
        let b = hazard.bands_m;
        let labels = [
            format!("shared space, 0-{:.0} m", b[0]),
            format!("shared space, {:.0}-{:.0} m", b[0], b[1]),
            format!("shared space, {:.0}-{:.0} m", b[1], b[2]),
        ];
        for (c, l) in hazard.style.bands.iter().zip(labels) {
            self.legend
                .push(LegendItem::new(Swatch::Patch(seen(*c)), l));
        }
        self.legend.push(LegendItem::new(
            Swatch::Patch(seen(hazard.style.intersection)),
            format!("intersection, 0-{:.0} m", hazard.intersection_m),
        ));
        if let Some(e) = hazard.edge_values() {
            self.legend.push(LegendItem::new(
                Swatch::Ramp,
                format!("{} 0 - {:.3}", e.label(), e.max()),
            ));
        }
    }

    /// Draws a polyline.
    pub fn draw_line(&mut self, coords: &[LonLat], color: Color, width: f32, dashed: bool) {
        let pts: Vec<[f64; 2]> = coords.iter().map(|p| project(*p)).collect();
        self.keep_clear
            .extend(pts.iter().map(|p| self.view.to_px(*p)));
        let mut pb = PathBuilder::new();
        add_polyline(&mut pb, &self.view, &pts);
        let Some(path) = pb.finish() else { return };
        let mut paint = Paint {
            anti_alias: true,
            ..Paint::default()
        };
        // A white halo keeps the line readable over any background.
        paint.set_color(Color::from_rgba8(255, 255, 255, 200));
        let mut halo = round_stroke(width + 3.0);
        let mut stroke = round_stroke(width);
        if dashed {
            halo.line_cap = LineCap::Butt;
            stroke.line_cap = LineCap::Butt;
            stroke.dash = StrokeDash::new(vec![width * 2.5, width * 1.5], 0.0);
        }
        self.pixmap
            .stroke_path(&path, &paint, &halo, Transform::identity(), None);
        paint.set_color(color);
        self.pixmap
            .stroke_path(&path, &paint, &stroke, Transform::identity(), None);
    }

    /// Draws a round marker with a one-letter label.
    pub fn draw_marker(&mut self, at: LonLat, color: Color, label: &str) {
        let (x, y) = self.view.lonlat_to_px(at);
        // A marker weighs as much as a long stretch of line.
        self.keep_clear.extend(std::iter::repeat_n((x, y), 50));
        let mut paint = Paint {
            anti_alias: true,
            ..Paint::default()
        };
        paint.set_color(Color::WHITE);
        fill_circle(&mut self.pixmap, x, y, 12.0, &paint);
        paint.set_color(color);
        fill_circle(&mut self.pixmap, x, y, 10.0, &paint);
        let w = text_width(label, 13.0);
        draw_text(
            &mut self.pixmap,
            label,
            x - w / 2.0,
            y + 5.0,
            13.0,
            Color::WHITE,
        );
    }

    /// Adds a legend row.
    pub fn legend(&mut self, item: LegendItem) {
        self.legend.push(item);
    }

    /// Adds a line of text under the legend (figures, explanations).
    pub fn note(&mut self, line: impl Into<String>) {
        self.notes.push(line.into());
    }

    /// Draws title, legend, scale bar and attribution, and returns the picture.
    pub fn finish(mut self) -> Pixmap {
        self.draw_title();
        self.draw_legend();
        self.draw_scale();
        self.draw_attribution();
        self.pixmap
    }

    /// [`Figure::finish`] as PNG bytes.
    pub fn png(self) -> Vec<u8> {
        encode_png(&self.finish())
    }

    fn draw_title(&mut self) {
        let Some(title) = self.opts.title.clone() else {
            return;
        };
        let size = 20.0;
        let w = text_width(&title, size);
        panel(&mut self.pixmap, 12.0, 12.0, w + 24.0, size + 18.0);
        draw_text(
            &mut self.pixmap,
            &title,
            24.0,
            12.0 + size + 3.0,
            size,
            ink(),
        );
    }

    fn draw_legend(&mut self) {
        if self.legend.is_empty() && self.notes.is_empty() {
            return;
        }
        let size = 14.0;
        let row = 22.0;
        let sw = 34.0;
        let label_w = self
            .legend
            .iter()
            .map(|i| sw + 8.0 + text_width(&i.label, size))
            .chain(self.notes.iter().map(|n| text_width(n, size)))
            .fold(0.0, f32::max);
        let w = label_w + 24.0;
        let h = row * (self.legend.len() + self.notes.len()) as f32 + 16.0;
        let (x0, y0) = self.legend_corner(w, h);
        panel(&mut self.pixmap, x0, y0, w, h);
        let mut paint = Paint {
            anti_alias: true,
            ..Paint::default()
        };
        let mut y = y0 + 8.0;
        for item in self.legend.clone() {
            let cy = y + row / 2.0;
            let sx = x0 + 12.0;
            match item.swatch {
                Swatch::Line {
                    color,
                    width,
                    dashed,
                } => {
                    let mut pb = PathBuilder::new();
                    pb.move_to(sx, cy);
                    pb.line_to(sx + sw, cy);
                    if let Some(p) = pb.finish() {
                        paint.set_color(color);
                        let mut s = Stroke {
                            width,
                            ..Stroke::default()
                        };
                        if dashed {
                            s.dash = StrokeDash::new(vec![width * 2.5, width * 1.5], 0.0);
                        }
                        self.pixmap
                            .stroke_path(&p, &paint, &s, Transform::identity(), None);
                    }
                }
                Swatch::Disc(c) => {
                    paint.set_color(c);
                    fill_circle(&mut self.pixmap, sx + sw / 2.0, cy, 7.0, &paint);
                }
                Swatch::Patch(c) => {
                    paint.set_color(c);
                    if let Some(r) = Rect::from_xywh(sx, cy - 7.0, sw, 14.0) {
                        self.pixmap
                            .fill_rect(r, &paint, Transform::identity(), None);
                    }
                }
                Swatch::Ramp => {
                    for k in 0..5 {
                        paint.set_color(ramp((k as f32 + 0.5) / 5.0));
                        if let Some(r) =
                            Rect::from_xywh(sx + k as f32 * sw / 5.0, cy - 3.0, sw / 5.0, 6.0)
                        {
                            self.pixmap
                                .fill_rect(r, &paint, Transform::identity(), None);
                        }
                    }
                }
            }
            draw_text(
                &mut self.pixmap,
                &item.label,
                sx + sw + 8.0,
                cy + 5.0,
                size,
                ink(),
            );
            y += row;
        }
        for n in self.notes.clone() {
            draw_text(
                &mut self.pixmap,
                &n,
                x0 + 12.0,
                y + row / 2.0 + 5.0,
                size,
                ink(),
            );
            y += row;
        }
    }

    /// The top-left of the legend: the corner (top right first) that covers the fewest
    /// line and marker pixels.
    fn legend_corner(&self, w: f32, h: f32) -> (f32, f32) {
        let (pw, ph) = (self.pixmap.width() as f32, self.pixmap.height() as f32);
        let title_h = if self.opts.title.is_some() {
            52.0
        } else {
            12.0
        };
        let corners = [
            (pw - w - 12.0, 12.0),
            (12.0, title_h),
            (pw - w - 12.0, ph - h - 30.0),
            (12.0, ph - h - 60.0),
        ];
        let covered = |&(x, y): &(f32, f32)| {
            self.keep_clear
                .iter()
                .filter(|&&(px, py)| {
                    px >= x - 8.0 && px <= x + w + 8.0 && py >= y - 8.0 && py <= y + h + 8.0
                })
                .count()
        };
        corners
            .iter()
            .copied()
            .min_by_key(|c| covered(c))
            .unwrap_or(corners[0])
    }

    fn draw_scale(&mut self) {
        let m_per_px = self.view.ground_m_per_px();
        let max_m = m_per_px * self.pixmap.width() as f64 / 5.0;
        let mut len = 1.0;
        for exp in 0..8 {
            for f in [1.0, 2.0, 5.0] {
                let c = f * 10f64.powi(exp);
                if c <= max_m {
                    len = c;
                }
            }
        }
        let px = (len / m_per_px) as f32;
        let label = if len >= 1000.0 {
            format!("{} km", len / 1000.0)
        } else {
            format!("{len} m")
        };
        let x0 = 20.0;
        let y0 = self.pixmap.height() as f32 - 34.0;
        panel(
            &mut self.pixmap,
            x0 - 8.0,
            y0 - 22.0,
            px + 16.0 + 60.0,
            40.0,
        );
        let mut paint = Paint::default();
        paint.set_color(ink());
        if let Some(r) = Rect::from_xywh(x0, y0, px, 6.0) {
            self.pixmap
                .fill_rect(r, &paint, Transform::identity(), None);
        }
        paint.set_color(Color::WHITE);
        if let Some(r) = Rect::from_xywh(x0 + px / 2.0, y0 + 1.0, px / 2.0 - 1.0, 4.0) {
            self.pixmap
                .fill_rect(r, &paint, Transform::identity(), None);
        }
        draw_text(&mut self.pixmap, "0", x0 - 3.0, y0 - 6.0, 12.0, ink());
        draw_text(
            &mut self.pixmap,
            &label,
            x0 + px - 6.0,
            y0 - 6.0,
            12.0,
            ink(),
        );
    }

    fn draw_attribution(&mut self) {
        let text = self.opts.attribution.clone();
        let size = 12.0;
        let w = text_width(&text, size);
        let (pw, ph) = (self.pixmap.width() as f32, self.pixmap.height() as f32);
        let mut paint = Paint::default();
        paint.set_color(Color::from_rgba8(255, 255, 255, 210));
        if let Some(r) = Rect::from_xywh(pw - w - 16.0, ph - 22.0, w + 16.0, 22.0) {
            self.pixmap
                .fill_rect(r, &paint, Transform::identity(), None);
        }
        draw_text(&mut self.pixmap, &text, pw - w - 8.0, ph - 7.0, size, ink());
    }
}

fn fill_circle(p: &mut Pixmap, x: f32, y: f32, r: f32, paint: &Paint) {
    if let Some(c) = PathBuilder::from_circle(x, y, r) {
        p.fill_path(&c, paint, FillRule::Winding, Transform::identity(), None);
    }
}

fn panel(p: &mut Pixmap, x: f32, y: f32, w: f32, h: f32) {
    let Some(r) = Rect::from_xywh(x, y, w, h) else {
        return;
    };
    let mut paint = Paint::default();
    paint.set_color(Color::from_rgba8(255, 255, 255, 235));
    p.fill_rect(r, &paint, Transform::identity(), None);
    let path = PathBuilder::from_rect(r);
    paint.set_color(Color::from_rgba8(0x99, 0x99, 0x99, 255));
    p.stroke_path(
        &path,
        &paint,
        &Stroke {
            width: 1.0,
            ..Stroke::default()
        },
        Transform::identity(),
        None,
    );
}

/// Social route colour in figures and on the page.
pub fn social_color() -> Color {
    Color::from_rgba8(0x1f, 0x6f, 0xd1, 0xff)
}
/// Shortest route colour.
pub fn shortest_color() -> Color {
    Color::from_rgba8(0xd6, 0x27, 0x28, 0xff)
}

/// The hazard map of a box: roads, zone bands, intersections (and edge shading if the layer
/// carries values), with legend, scale bar and attribution.
pub fn hazard_map(
    base: &BaseLayer,
    hazard: &HazardLayer,
    area: BBox,
    opts: FigureOptions,
) -> Vec<u8> {
    let mut f = Figure::new(area, opts);
    f.draw_base(base);
    f.draw_hazard(hazard);
    f.png()
}

/// What a route comparison shows: the two routes and lines of explanation.
#[derive(Debug, Clone, PartialEq)]
pub struct RouteComparison<'a> {
    /// The socially acceptable route.
    pub social: &'a [LonLat],
    /// The shortest route.
    pub shortest: &'a [LonLat],
    /// Legend label of the social route (e.g. with its length).
    pub social_label: String,
    /// Legend label of the shortest route.
    pub shortest_label: String,
    /// Lines of text under the legend.
    pub notes: Vec<String>,
}

/// The area a set of lines needs, grown by `frac` of its size on each side (at least 150 m).
pub fn area_of(lines: &[&[LonLat]], frac: f64) -> Option<BBox> {
    let mut b = BBox::EMPTY;
    for p in lines.iter().flat_map(|l| l.iter()) {
        b.extend(*p);
    }
    if !b.min_lon.is_finite() {
        return None;
    }
    let dlon = ((b.max_lon - b.min_lon) * frac).max(0.002);
    let dlat = ((b.max_lat - b.min_lat) * frac).max(0.0014);
    Some(BBox {
        min_lon: b.min_lon - dlon,
        min_lat: b.min_lat - dlat,
        max_lon: b.max_lon + dlon,
        max_lat: b.max_lat + dlat,
    })
}

/// A route comparison as in the study's Fig. 3: the shortest route (red, dashed) and the
/// social route (blue) over the roads and the hazard overlay, origin A and destination B.
pub fn route_comparison(
    base: &BaseLayer,
    hazard: Option<&HazardLayer>,
    routes: &RouteComparison<'_>,
    opts: FigureOptions,
) -> Vec<u8> {
    let area = area_of(&[routes.social, routes.shortest], 0.12).unwrap_or(BBox {
        min_lon: -0.01,
        min_lat: -0.01,
        max_lon: 0.01,
        max_lat: 0.01,
    });
    let mut f = Figure::new(area, opts);
    f.draw_base(base);
    if let Some(h) = hazard {
        f.draw_hazard(h);
    }
    f.draw_line(routes.shortest, shortest_color(), 5.0, true);
    f.draw_line(routes.social, social_color(), 5.0, false);
    f.legend.insert(
        0,
        LegendItem::new(
            Swatch::Line {
                color: shortest_color(),
                width: 4.0,
                dashed: true,
            },
            routes.shortest_label.clone(),
        ),
    );
    f.legend.insert(
        0,
        LegendItem::new(
            Swatch::Line {
                color: social_color(),
                width: 4.0,
                dashed: false,
            },
            routes.social_label.clone(),
        ),
    );
    for n in &routes.notes {
        f.note(n.clone());
    }
    let start = routes.social.first().or(routes.shortest.first()).copied();
    let end = routes.social.last().or(routes.shortest.last()).copied();
    if let Some(a) = start {
        f.draw_marker(a, Color::from_rgba8(0x1a, 0x98, 0x50, 255), "A");
    }
    if let Some(b) = end {
        f.draw_marker(b, Color::from_rgba8(0x33, 0x33, 0x33, 255), "B");
    }
    f.png()
}
