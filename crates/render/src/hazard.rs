//! The hazard overlay of the study's Fig. 1: shared-space zones with their 100/200/300 m bands
//! in three shades of pink, specific intersections with their 100 m disc in violet, and an
//! optional shading of edges by a per-edge value (betweenness, hazard score).

use crate::base::{add_polyline, round_stroke};
use crate::mercator::{MercRect, View, project, stretch};
use rstar::primitives::{GeomWithData, Rectangle};
use rstar::{AABB, RTree};
use shyway_core::{LonLat, ZoneKind, ZoneShape, Zones};
use tiny_skia::{Color, FillRule, Paint, PathBuilder, Pixmap, PixmapPaint, Transform};

/// Colours and opacity of the overlay.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HazardStyle {
    /// Band colours, innermost (0-100 m) first.
    pub bands: [Color; 3],
    /// Intersection disc colour.
    pub intersection: Color,
    /// Opacity of the discs over the map.
    pub opacity: f32,
}

impl Default for HazardStyle {
    fn default() -> Self {
        HazardStyle {
            bands: [
                Color::from_rgba8(0xe0, 0x3e, 0x8c, 255),
                Color::from_rgba8(0xf2, 0x8e, 0xbd, 255),
                Color::from_rgba8(0xfb, 0xcf, 0xe3, 255),
            ],
            intersection: Color::from_rgba8(0x80, 0x3d, 0xd8, 255),
            opacity: 0.55,
        }
    }
}

#[derive(Debug, Clone)]
enum Shape {
    /// Centre in Mercator metres and Mercator metres per ground metre there.
    Point([f64; 2], f64),
    /// Rings in Mercator metres and the stretch at the first vertex.
    Polygon(Vec<Vec<[f64; 2]>>, f64),
}

impl Shape {
    fn of(shape: &ZoneShape) -> Self {
        match shape {
            ZoneShape::Point(p) => Shape::Point(project(*p), stretch(p.lat)),
            ZoneShape::Polygon(rings) => {
                let lat = rings
                    .first()
                    .and_then(|r| r.first())
                    .map_or(0.0, |p: &LonLat| p.lat);
                Shape::Polygon(
                    rings
                        .iter()
                        .map(|r| r.iter().map(|p| project(*p)).collect())
                        .collect(),
                    stretch(lat),
                )
            }
        }
    }

    fn rect(&self, ground_m: f64) -> MercRect {
        let mut r = MercRect::EMPTY;
        match self {
            Shape::Point(c, k) => {
                r.extend(*c);
                r.inflate(ground_m * k)
            }
            Shape::Polygon(rings, k) => {
                for p in rings.iter().flatten() {
                    r.extend(*p);
                }
                r.inflate(ground_m * k)
            }
        }
    }

    /// Fills the shape grown by `ground_m` metres.
    fn fill_buffer(&self, pixmap: &mut Pixmap, view: &View, ground_m: f64, paint: &Paint) {
        match self {
            Shape::Point(c, k) => {
                let (x, y) = view.to_px(*c);
                let r = (ground_m * k * view.px_per_m) as f32;
                if let Some(p) = PathBuilder::from_circle(x, y, r.max(0.5)) {
                    pixmap.fill_path(&p, paint, FillRule::Winding, Transform::identity(), None);
                }
            }
            Shape::Polygon(rings, k) => {
                let mut pb = PathBuilder::new();
                for ring in rings {
                    add_polyline(&mut pb, view, ring);
                    pb.close();
                }
                if let Some(p) = pb.finish() {
                    pixmap.fill_path(&p, paint, FillRule::EvenOdd, Transform::identity(), None);
                    let w = (2.0 * ground_m * k * view.px_per_m) as f32;
                    if w > 0.0 {
                        pixmap.stroke_path(
                            &p,
                            paint,
                            &round_stroke(w),
                            Transform::identity(),
                            None,
                        );
                    }
                }
            }
        }
    }
}

type Entry = GeomWithData<Rectangle<[f64; 2]>, u32>;

/// A value per edge polyline, drawn as a colour ramp (pale yellow to dark red).
#[derive(Debug)]
pub struct EdgeValues {
    lines: Vec<(Vec<[f64; 2]>, f32)>,
    tree: RTree<Entry>,
    max: f32,
    label: String,
}

impl EdgeValues {
    /// Lines with values; the ramp spans 0 to the largest value (or `max` when given).
    pub fn new(lines: impl IntoIterator<Item = (Vec<LonLat>, f64)>, max: Option<f64>) -> Self {
        let mut lines: Vec<(Vec<[f64; 2]>, f32)> = lines
            .into_iter()
            .filter(|(g, v)| g.len() >= 2 && v.is_finite())
            .map(|(g, v)| (g.iter().map(|p| project(*p)).collect(), v as f32))
            .collect();
        // Low values first so that high ones end up on top.
        lines.sort_by(|a, b| a.1.total_cmp(&b.1));
        let top = max
            .map(|m| m as f32)
            .unwrap_or_else(|| lines.iter().map(|l| l.1).fold(0.0, f32::max));
        let entries = lines
            .iter()
            .enumerate()
            .map(|(i, (pts, _))| {
                let mut b = MercRect::EMPTY;
                for p in pts {
                    b.extend(*p);
                }
                GeomWithData::new(
                    Rectangle::from_corners([b.min_x, b.min_y], [b.max_x, b.max_y]),
                    i as u32,
                )
            })
            .collect();
        EdgeValues {
            lines,
            tree: RTree::bulk_load(entries),
            max: top,
            label: "edge value".into(),
        }
    }

    /// Names the values in legends (e.g. `BC`).
    pub fn with_label(mut self, label: impl Into<String>) -> Self {
        self.label = label.into();
        self
    }

    /// The legend name of the values.
    pub fn label(&self) -> &str {
        &self.label
    }

    /// The ramp's top value.
    pub fn max(&self) -> f32 {
        self.max
    }

    fn render(&self, pixmap: &mut Pixmap, view: &View) {
        let zoom = view.zoom();
        let width = (3.0 * 1.5f64.powf(zoom - 15.0)).clamp(1.5, 14.0) as f32;
        let r = view.rect().inflate(width as f64 / view.px_per_m);
        let env = AABB::from_corners([r.min_x, r.min_y], [r.max_x, r.max_y]);
        let mut ix: Vec<u32> = self
            .tree
            .locate_in_envelope_intersecting(&env)
            .map(|e| e.data)
            .collect();
        ix.sort_unstable();
        // Ten colour steps, each one path.
        const STEPS: usize = 10;
        let mut builders: Vec<PathBuilder> = (0..STEPS).map(|_| PathBuilder::new()).collect();
        for i in ix {
            let (pts, v) = &self.lines[i as usize];
            let t = if self.max > 0.0 {
                (v / self.max).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let step = ((t * STEPS as f32) as usize).min(STEPS - 1);
            add_polyline(&mut builders[step], view, pts);
        }
        let mut paint = Paint {
            anti_alias: true,
            ..Paint::default()
        };
        for (step, pb) in builders.into_iter().enumerate() {
            if let Some(path) = pb.finish() {
                paint.set_color(ramp((step as f32 + 0.5) / STEPS as f32));
                pixmap.stroke_path(
                    &path,
                    &paint,
                    &round_stroke(width),
                    Transform::identity(),
                    None,
                );
            }
        }
    }
}

/// The value ramp, `t` in [0, 1]: pale yellow, orange, dark red.
pub fn ramp(t: f32) -> Color {
    let stops = [
        (0.0, [255.0, 237.0, 160.0]),
        (0.5, [253.0, 141.0, 60.0]),
        (1.0, [128.0, 0.0, 38.0]),
    ];
    let t = t.clamp(0.0, 1.0);
    let (a, b) = if t <= 0.5 {
        (stops[0], stops[1])
    } else {
        (stops[1], stops[2])
    };
    let f = (t - a.0) / (b.0 - a.0);
    let c = |i: usize| (a.1[i] + (b.1[i] - a.1[i]) * f) as u8;
    Color::from_rgba8(c(0), c(1), c(2), 235)
}

/// Zones, intersections and optional edge values, ready to draw.
#[derive(Debug)]
pub struct HazardLayer {
    zones: Vec<Shape>,
    intersections: Vec<Shape>,
    /// Band outer radii in metres, innermost first.
    pub bands_m: [f64; 3],
    /// Intersection radius in metres.
    pub intersection_m: f64,
    /// The look.
    pub style: HazardStyle,
    edges: Option<EdgeValues>,
}

impl HazardLayer {
    /// The shared spaces and intersections of a zone set, with the study's radii
    /// (bands 100/200/300 m, intersections 100 m).
    pub fn from_zones(zones: &Zones) -> Self {
        HazardLayer {
            zones: zones
                .of_kind(ZoneKind::SharedSpace)
                .map(|z| Shape::of(&z.shape))
                .collect(),
            intersections: zones
                .of_kind(ZoneKind::Intersection)
                .map(|z| Shape::of(&z.shape))
                .collect(),
            bands_m: [100.0, 200.0, 300.0],
            intersection_m: 100.0,
            style: HazardStyle::default(),
            edges: None,
        }
    }

    /// Adds a shading of edges by value (drawn over the discs).
    pub fn with_edge_values(mut self, values: EdgeValues) -> Self {
        self.edges = Some(values);
        self
    }

    /// The edge values, if any.
    pub fn edge_values(&self) -> Option<&EdgeValues> {
        self.edges.as_ref()
    }

    /// Extent of everything the layer draws.
    pub fn bounds(&self) -> MercRect {
        let mut r = MercRect::EMPTY;
        for s in &self.zones {
            let b = s.rect(self.bands_m[2]);
            r.extend([b.min_x, b.min_y]);
            r.extend([b.max_x, b.max_y]);
        }
        for s in &self.intersections {
            let b = s.rect(self.intersection_m);
            r.extend([b.min_x, b.min_y]);
            r.extend([b.max_x, b.max_y]);
        }
        if let Some(e) = &self.edges {
            for (pts, _) in &e.lines {
                for p in pts {
                    r.extend(*p);
                }
            }
        }
        r
    }

    /// True when `view` would show anything of this layer.
    pub fn shows_anything(&self, view: &View) -> bool {
        let v = view.rect();
        self.zones
            .iter()
            .any(|s| s.rect(self.bands_m[2]).intersects(&v))
            || self
                .intersections
                .iter()
                .any(|s| s.rect(self.intersection_m).intersects(&v))
            || self.edges.as_ref().is_some_and(|e| {
                let env = AABB::from_corners([v.min_x, v.min_y], [v.max_x, v.max_y]);
                e.tree
                    .locate_in_envelope_intersecting(&env)
                    .next()
                    .is_some()
            })
    }

    /// Draws the overlay: bands outermost first (so overlapping zones show the highest band),
    /// intersections over them, all at the style's opacity; then the edge shading and the
    /// centre marks. Returns false when nothing was in view.
    pub fn render(&self, pixmap: &mut Pixmap, view: &View) -> bool {
        if !self.shows_anything(view) {
            return false;
        }
        let v = view.rect();
        let Some(mut discs) = Pixmap::new(pixmap.width(), pixmap.height()) else {
            return false;
        };
        let mut paint = Paint {
            anti_alias: true,
            ..Paint::default()
        };
        for band in (0..3).rev() {
            paint.set_color(self.style.bands[band]);
            let r = self.bands_m[band];
            for s in self.zones.iter().filter(|s| s.rect(r).intersects(&v)) {
                s.fill_buffer(&mut discs, view, r, &paint);
            }
        }
        paint.set_color(self.style.intersection);
        let r = self.intersection_m;
        for s in self
            .intersections
            .iter()
            .filter(|s| s.rect(r).intersects(&v))
        {
            s.fill_buffer(&mut discs, view, r, &paint);
        }
        pixmap.draw_pixmap(
            0,
            0,
            discs.as_ref(),
            &PixmapPaint {
                opacity: self.style.opacity,
                ..PixmapPaint::default()
            },
            Transform::identity(),
            None,
        );
        if let Some(e) = &self.edges {
            e.render(pixmap, view);
        }
        // Centre marks where they are big enough to read.
        if view.zoom() >= 13.0 {
            let dot = (1.5 * 1.3f64.powf(view.zoom() - 13.0)).min(6.0) as f32;
            for (shapes, color) in [
                (&self.zones, Color::from_rgba8(0x9c, 0x1a, 0x5b, 255)),
                (
                    &self.intersections,
                    Color::from_rgba8(0x4b, 0x1d, 0x8a, 255),
                ),
            ] {
                paint.set_color(color);
                for s in shapes.iter() {
                    if let Shape::Point(c, _) = s {
                        let (x, y) = view.to_px(*c);
                        if let Some(p) = PathBuilder::from_circle(x, y, dot) {
                            pixmap.fill_path(
                                &p,
                                &paint,
                                FillRule::Winding,
                                Transform::identity(),
                                None,
                            );
                        }
                    }
                }
            }
        }
        true
    }
}
