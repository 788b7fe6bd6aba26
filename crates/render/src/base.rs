//! The base layer: the street graph's roads, precomputed in Web-Mercator metres with an
//! R-tree over their extents, drawn by class.

use crate::mercator::{MercRect, View, project};
use crate::style::{CLASSES, RoadClass, max_width};
use rstar::primitives::{GeomWithData, Rectangle};
use rstar::{AABB, RTree};
use shyway_core::{LonLat, StreetGraph};
use std::collections::HashSet;
use tiny_skia::{LineCap, LineJoin, Paint, PathBuilder, Pixmap, Stroke, StrokeDash, Transform};

type Entry = GeomWithData<Rectangle<[f64; 2]>, u32>;

/// One drawable road piece.
#[derive(Debug, Clone)]
struct Road {
    class: RoadClass,
    pts: Vec<[f64; 2]>,
}

/// The roads of one graph, ready to draw at any scale.
#[derive(Debug)]
pub struct BaseLayer {
    /// Sorted by class (drawing order), so sorted indices draw in order.
    roads: Vec<Road>,
    tree: RTree<Entry>,
    bounds: MercRect,
}

impl BaseLayer {
    /// The roads of a street graph. The two directions of a two-way street (and parallel
    /// copies of the same way between the same nodes) are drawn once.
    pub fn from_graph(graph: &StreetGraph) -> Self {
        let mut seen = HashSet::new();
        let lines = graph.edges().filter_map(|(_, u, v, e)| {
            let (a, b) = if u.0 <= v.0 { (u.0, v.0) } else { (v.0, u.0) };
            let key = (a, b, e.way_id().0, (e.length_m * 10.0).round() as i64);
            seen.insert(key).then(|| (e.highway(), e.geometry.clone()))
        });
        Self::from_polylines(lines)
    }

    /// Roads from `(highway class, coordinates)` pairs.
    pub fn from_polylines<S, I>(lines: I) -> Self
    where
        S: AsRef<str>,
        I: IntoIterator<Item = (S, Vec<LonLat>)>,
    {
        let mut roads: Vec<Road> = lines
            .into_iter()
            .filter(|(_, g)| g.len() >= 2)
            .map(|(h, g)| Road {
                class: RoadClass::of_highway(h.as_ref()),
                pts: g.iter().map(|p| project(*p)).collect(),
            })
            .collect();
        roads.sort_by_key(|r| r.class);
        let mut bounds = MercRect::EMPTY;
        let entries = roads
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let mut b = MercRect::EMPTY;
                for p in &r.pts {
                    b.extend(*p);
                }
                bounds.extend([b.min_x, b.min_y]);
                bounds.extend([b.max_x, b.max_y]);
                GeomWithData::new(
                    Rectangle::from_corners([b.min_x, b.min_y], [b.max_x, b.max_y]),
                    i as u32,
                )
            })
            .collect();
        BaseLayer {
            roads,
            tree: RTree::bulk_load(entries),
            bounds,
        }
    }

    /// Number of road pieces.
    pub fn len(&self) -> usize {
        self.roads.len()
    }

    /// True when there is nothing to draw.
    pub fn is_empty(&self) -> bool {
        self.roads.is_empty()
    }

    /// The extent of all roads in Mercator metres.
    pub fn bounds(&self) -> MercRect {
        self.bounds
    }

    /// Indices of the roads visible in `view`, in drawing order.
    fn visible(&self, view: &View) -> Vec<u32> {
        let zoom = view.zoom();
        let margin = max_width(zoom) as f64 / view.px_per_m;
        let r = view.rect().inflate(margin);
        if self.is_empty() || !r.intersects(&self.bounds) {
            return Vec::new();
        }
        let env = AABB::from_corners([r.min_x, r.min_y], [r.max_x, r.max_y]);
        let mut ix: Vec<u32> = self
            .tree
            .locate_in_envelope_intersecting(&env)
            .map(|e| e.data)
            .filter(|&i| self.roads[i as usize].class.style().visible(zoom))
            .collect();
        ix.sort_unstable();
        ix
    }

    /// True when `view` would show at least one road.
    pub fn shows_anything(&self, view: &View) -> bool {
        !self.visible(view).is_empty()
    }

    /// Draws the roads in `view` onto `pixmap` (which has the view's size): all casings
    /// first, then the fills, each class as one path. Returns the number of roads drawn.
    pub fn render(&self, pixmap: &mut Pixmap, view: &View) -> usize {
        let ix = self.visible(view);
        if ix.is_empty() {
            return 0;
        }
        let zoom = view.zoom();
        // One path per class.
        let mut paths = Vec::new();
        let mut start = 0;
        while start < ix.len() {
            let class = self.roads[ix[start] as usize].class;
            let mut end = start;
            let mut pb = PathBuilder::new();
            while end < ix.len() && self.roads[ix[end] as usize].class == class {
                add_polyline(&mut pb, view, &self.roads[ix[end] as usize].pts);
                end += 1;
            }
            if let Some(p) = pb.finish() {
                paths.push((class, p));
            }
            start = end;
        }
        let mut paint = Paint {
            anti_alias: true,
            ..Paint::default()
        };
        let cased = zoom >= 14.5;
        if cased {
            for (class, path) in &paths {
                let s = class.style();
                if let Some(c) = s.casing {
                    paint.set_color(c);
                    let stroke = round_stroke(s.width(zoom) + 2.0);
                    pixmap.stroke_path(path, &paint, &stroke, Transform::identity(), None);
                }
            }
        }
        for (class, path) in &paths {
            let s = class.style();
            // Without casings the light fills vanish on a light background: draw the
            // outline colour instead.
            paint.set_color(if cased {
                s.fill
            } else {
                s.casing.unwrap_or(s.fill)
            });
            let w = s.width(zoom);
            let mut stroke = round_stroke(w);
            if let Some([on, off]) = s.dash {
                let scale = w.max(1.5);
                stroke.line_cap = LineCap::Butt;
                stroke.dash = StrokeDash::new(vec![on * scale, off * scale], 0.0);
            }
            pixmap.stroke_path(path, &paint, &stroke, Transform::identity(), None);
        }
        ix.len()
    }
}

/// A stroke with round caps and joins.
pub(crate) fn round_stroke(width: f32) -> Stroke {
    Stroke {
        width,
        line_cap: LineCap::Round,
        line_join: LineJoin::Round,
        ..Stroke::default()
    }
}

/// Appends a polyline in Mercator metres, skipping vertices closer than half a pixel to the
/// last one kept (the last vertex is always kept).
pub(crate) fn add_polyline(pb: &mut PathBuilder, view: &View, pts: &[[f64; 2]]) {
    let Some((first, rest)) = pts.split_first() else {
        return;
    };
    let (mut lx, mut ly) = view.to_px(*first);
    pb.move_to(lx, ly);
    let n = rest.len();
    for (i, p) in rest.iter().enumerate() {
        let (x, y) = view.to_px(*p);
        if i + 1 == n || (x - lx).abs() + (y - ly).abs() >= 0.5 {
            pb.line_to(x, y);
            lx = x;
            ly = y;
        }
    }
}

/// Every class drawn by [`BaseLayer::render`] at `zoom`, for legends.
pub fn classes_at(zoom: f64) -> Vec<RoadClass> {
    CLASSES
        .iter()
        .copied()
        .filter(|c| c.style().visible(zoom))
        .collect()
}
