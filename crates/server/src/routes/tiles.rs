//! `GET /tiles/{z}/{x}/{y}.png` (the street graph, `?profile=type1|type2`) and
//! `GET /tiles/hazard/{z}/{x}/{y}.png` (zone bands and intersections): 256-px XYZ tiles
//! drawn by `shyway-render`, off the async executor, kept in a bounded LRU cache, with
//! `Cache-Control` and an `ETag`. Also serves the browser map: `/`, `/static/...` and
//! `/favicon.ico` (a redirect to `static/favicon.svg`).

use crate::embedded::ATTRIBUTION;
use crate::error::ErrorBody;
use crate::error::{AppError, Result};
use crate::routes::params::Params;
use crate::routes::route::profile_graph;
use crate::state::AppState;
use axum::body::{Body, Bytes};
use axum::extract::{Path, RawQuery, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::{Json, Router};
use serde::{Deserialize, Serialize};
use shyway_core::HazardParams;
use shyway_render::{
    BaseLayer, HazardLayer, TileCache, TileId, empty_tile_png, etag, render_base_png,
    render_hazard_png,
};
use std::collections::BTreeMap;
use std::convert::Infallible;
use std::path::PathBuf;
use std::sync::{Arc, OnceLock};
use tower_http::services::{ServeDir, ServeFile};
use utoipa::{IntoParams, ToSchema};

/// Rendered tiles kept in memory (about 10-40 KiB each).
pub const TILE_CACHE_ENTRIES: usize = 4096;

/// `Cache-Control` of tiles and figures.
pub const CACHE_CONTROL: &str = "public, max-age=86400";

/// Which tile layer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Layer {
    Base,
    Hazard,
}

type Key = (Layer, String, u8, u32, u32);

/// Binary content (PNG images, files).
#[derive(Debug)]
pub struct Binary;

impl utoipa::PartialSchema for Binary {
    fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::schema::Schema> {
        use utoipa::openapi::schema::{KnownFormat, ObjectBuilder, SchemaFormat, Type};
        ObjectBuilder::new()
            .schema_type(Type::String)
            .format(Some(SchemaFormat::KnownFormat(KnownFormat::Binary)))
            .into()
    }
}

impl ToSchema for Binary {}

/// Tile address (Web Mercator, XYZ).
#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Path)]
pub struct TilePath {
    /// Zoom level, 0 to 20.
    #[param(value_type = u32, minimum = 0, maximum = 20)]
    pub z: String,
    /// Column, below `2^z` (a column outside the world at this zoom is 404).
    #[param(value_type = u32, maximum = 1048575)]
    pub x: String,
    /// Row followed by `.png`, e.g. `11720.png` (a row outside the world is 404).
    #[param(pattern = r"^[0-9]{1,7}\.png$", example = "11720.png")]
    pub y: String,
}

/// The `profile` of a tile or TileJSON request.
#[derive(Debug, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct ProfileQuery {
    /// A configured profile (built in: `type1`, the default, and `type2`).
    #[serde(default)]
    pub profile: Option<String>,
}

/// TileJSON 3.0.0 of the street tiles, with the hazard overlay.
#[derive(Debug, Serialize, ToSchema)]
pub struct TileJson {
    /// `3.0.0`.
    pub tilejson: String,
    /// Name.
    pub name: String,
    /// The street tile URL template.
    pub tiles: Vec<String>,
    /// Overlay URL templates: `hazard`.
    pub overlays: BTreeMap<String, Vec<String>>,
    /// Lowest zoom.
    pub minzoom: u8,
    /// Highest zoom.
    pub maxzoom: u8,
    /// `[min_lon, min_lat, max_lon, max_lat]` of the data.
    pub bounds: [f64; 4],
    /// `[lon, lat, zoom]` where the data is densest (the median node).
    pub center: [f64; 3],
    /// Data attribution.
    pub attribution: String,
}

/// A finished PNG and its ETag.
#[derive(Debug, Clone)]
pub struct Png {
    /// The bytes.
    pub bytes: Bytes,
    /// Quoted strong ETag.
    pub etag: Arc<str>,
}

impl Png {
    /// Wraps encoded bytes.
    pub fn new(bytes: Vec<u8>) -> Self {
        let etag = etag(&bytes).into();
        Png {
            bytes: Bytes::from(bytes),
            etag,
        }
    }
}

/// What the rendering endpoints share: the service state, the drawable layers (built on
/// first use) and the tile cache.
#[derive(Debug, Clone)]
pub struct RenderState {
    /// The service state.
    pub app: AppState,
    inner: Arc<Inner>,
}

#[derive(Debug)]
struct Inner {
    base: BTreeMap<String, OnceLock<Arc<BaseLayer>>>,
    hazard: OnceLock<Arc<HazardLayer>>,
    cache: TileCache<Key, Png>,
    empty: Png,
}

impl RenderState {
    /// For a service state; nothing is drawn or precomputed until asked for.
    pub fn new(app: AppState) -> Self {
        let base = app
            .city()
            .graphs
            .keys()
            .map(|k| (k.clone(), OnceLock::new()))
            .collect();
        let tile_bytes = (app.config().routing.tile_cache_mb * 1024.0 * 1024.0) as usize;
        RenderState {
            app,
            inner: Arc::new(Inner {
                base,
                hazard: OnceLock::new(),
                cache: TileCache::with_budget(TILE_CACHE_ENTRIES, tile_bytes, |p: &Png| {
                    p.bytes.len() + p.etag.len() + 64
                }),
                empty: Png::new(empty_tile_png().to_vec()),
            }),
        }
    }

    /// The base layer of a profile (built once; CPU-bound, call off the executor).
    pub fn base(&self, profile: &str) -> Result<Arc<BaseLayer>> {
        let graph = profile_graph(&self.app, profile)?;
        let cell = self
            .inner
            .base
            .get(profile)
            .ok_or_else(|| AppError::Internal(format!("no layer slot for {profile}")))?;
        Ok(Arc::clone(
            cell.get_or_init(|| Arc::new(BaseLayer::from_graph(&graph))),
        ))
    }

    /// The city's hazard overlay with the default (Table 1, column 2) radii.
    pub fn hazard(&self) -> Arc<HazardLayer> {
        Arc::clone(self.inner.hazard.get_or_init(|| {
            Arc::new(hazard_layer_for(
                &self.app.city().zones,
                &HazardParams::default(),
            ))
        }))
    }
}

/// A hazard overlay for zones with the band and intersection radii of `params`.
pub fn hazard_layer_for(zones: &shyway_core::Zones, params: &HazardParams) -> HazardLayer {
    let mut h = HazardLayer::from_zones(zones);
    h.bands_m = [params.band_m, 2.0 * params.band_m, 3.0 * params.band_m];
    h.intersection_m = params.pa_radius_m;
    h
}

/// The tile, figure and page routes, with their own shared render state.
pub fn router(state: &AppState) -> Router<AppState> {
    let rs = RenderState::new(state.clone());
    let dir = static_dir();
    let files = ServeDir::new(&dir)
        .call_fallback_on_method_not_allowed(true)
        .not_found_service(tower::service_fn(
            |req: axum::extract::Request| async move {
                let path = req
                    .extensions()
                    .get::<axum::extract::OriginalUri>()
                    .map_or_else(|| req.uri().path().to_owned(), |u| u.path().to_owned());
                Ok::<_, Infallible>(
                    AppError::NotFound(format!("no file at {path}")).into_response(),
                )
            },
        ));
    Router::new()
        .route("/tiles.json", get(tilejson))
        .route("/tiles/{z}/{x}/{y}", get(base_tile))
        .route("/tiles/hazard/{z}/{x}/{y}", get(hazard_tile))
        .route("/hazard-layer.png", get(super::figures::hazard_layer_png))
        .route("/route.png", get(super::figures::route_png))
        .route_service("/", ServeFile::new(dir.join("index.html")))
        .route_service("/index.html", ServeFile::new(dir.join("index.html")))
        // Browsers ask for /favicon.ico when a page (or a JSON answer) names no icon.
        .route("/favicon.ico", get(favicon))
        .nest_service("/static", files)
        .with_state(rs)
}

/// `GET /favicon.ico`.
#[utoipa::path(get, path = "/favicon.ico", tag = "maps",
    summary = "The page's icon: a permanent redirect to /static/favicon.svg",
    responses((status = 308, description = "Redirect to static/favicon.svg")))]
pub async fn favicon() -> axum::response::Redirect {
    axum::response::Redirect::permanent("static/favicon.svg")
}

/// Where the page's files are: `SHYWAY_STATIC_DIR`, else `./static` when it has an
/// `index.html`, else the source tree's `static/`.
pub fn static_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("SHYWAY_STATIC_DIR") {
        return PathBuf::from(d);
    }
    let local = PathBuf::from("static");
    if local.join("index.html").is_file() {
        return local;
    }
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../static"))
}

fn parse_tile(z: &str, x: &str, y: &str) -> Result<TileId> {
    let num = |name: &str, s: &str| {
        s.parse::<u64>().map_err(|_| {
            AppError::InvalidValue(format!("tile {name} must be a whole number, got {s:?}"))
        })
    };
    let y = y.strip_suffix(".png").ok_or_else(|| {
        AppError::InvalidValue(format!("tile row must look like ROW.png, got {y:?}"))
    })?;
    let z = num("z", z)?;
    let (x, y) = (num("x", x)?, num("y", y)?);
    // A tile outside the world at its zoom does not exist; a zoom beyond the range is wrong.
    TileId::new(z.min(u32::MAX as u64) as u32, x, y).map_err(|e| match e {
        shyway_render::TileError::OutOfRange { .. } => AppError::NotFound(e.to_string()),
        _ => AppError::InvalidValue(e.to_string()),
    })
}

async fn tile(
    rs: RenderState,
    layer: Layer,
    (z, x, y): (String, String, String),
    query: Option<String>,
    headers: HeaderMap,
) -> Result<Response> {
    let id = parse_tile(&z, &x, &y)?;
    let mut p = Params::from_query(query.as_deref())?;
    let name = p
        .typed::<ProfileQuery>()?
        .profile
        .unwrap_or_else(|| "type1".into());
    profile_graph(&rs.app, &name)?;
    // The overlay does not depend on the profile.
    let profile = if layer == Layer::Base {
        name
    } else {
        String::new()
    };
    p.finish()?;
    let key = (layer, profile, id.z, id.x, id.y);
    let png = match rs.inner.cache.get(&key) {
        Some(png) => png,
        None => {
            let rs2 = rs.clone();
            let profile = key.1.clone();
            let work = rs.app.work().clone();
            let bytes = work
                .run("tile", move |_| -> Result<Vec<u8>> {
                    // One tile is a few milliseconds: not worth checking for cancellation.
                    Ok(match layer {
                        Layer::Base => render_base_png(&*rs2.base(&profile)?, id),
                        Layer::Hazard => render_hazard_png(&rs2.hazard(), id),
                    })
                })
                .await?;
            if bytes == empty_tile_png() {
                rs.inner.empty.clone()
            } else {
                let png = Png::new(bytes);
                rs.inner.cache.put(key, png.clone());
                let c = &rs.inner.cache;
                crate::metrics::cache_size("tiles", c.len(), c.bytes());
                png
            }
        }
    };
    Ok(png_response(&png, &headers))
}

/// A PNG answer with caching headers, or 304 when the client's `If-None-Match` matches.
pub fn png_response(png: &Png, headers: &HeaderMap) -> Response {
    let matches = headers
        .get(header::IF_NONE_MATCH)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| {
            v.split(',')
                .any(|t| t.trim() == &*png.etag || t.trim() == "*")
        });
    let etag = HeaderValue::from_str(&png.etag).unwrap_or(HeaderValue::from_static("\"\""));
    let mut builder = Response::builder()
        .header(header::CACHE_CONTROL, CACHE_CONTROL)
        .header(header::ETAG, etag);
    let body = if matches {
        builder = builder.status(StatusCode::NOT_MODIFIED);
        Body::empty()
    } else {
        builder = builder
            .status(StatusCode::OK)
            .header(header::CONTENT_TYPE, "image/png");
        Body::from(png.bytes.clone())
    };
    builder
        .body(body)
        .unwrap_or_else(|e| AppError::Internal(e.to_string()).into_response())
}

/// `GET /tiles.json?profile=type1`: TileJSON 3.0.0 of both layers, with the data's bounds
/// and a centre where the data is densest (the median node position).
#[utoipa::path(get, path = "/tiles.json", tag = "maps",
    summary = "TileJSON 3.0.0 of the street and hazard tiles, with bounds and a centre",
    params(ProfileQuery),
    responses(
        (status = 200, description = "TileJSON", body = TileJson),
        (status = 304, description = "Unchanged (If-None-Match)"),
        (status = 400, description = "Unknown profile", body = ErrorBody),
        (status = 503, description = "Overloaded, timed out or shutting down; see Retry-After", body = ErrorBody),
    ))]
pub async fn tilejson(
    State(rs): State<RenderState>,
    RawQuery(q): RawQuery,
) -> Result<Json<TileJson>> {
    let mut p = Params::from_query(q.as_deref())?;
    let profile = p
        .typed::<ProfileQuery>()?
        .profile
        .unwrap_or_else(|| "type1".into());
    p.finish()?;
    let graph = profile_graph(&rs.app, &profile)?;
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(0.0)
    };
    let lon = median(graph.nodes().map(|(_, n)| n.pos.lon).collect());
    let lat = median(graph.nodes().map(|(_, n)| n.pos.lat).collect());
    let b = graph.bbox();
    Ok(Json(TileJson {
        tilejson: "3.0.0".into(),
        name: format!("Shyway {} ({profile})", rs.app.city().name),
        tiles: vec![format!("/tiles/{{z}}/{{x}}/{{y}}.png?profile={profile}")],
        overlays: BTreeMap::from([(
            "hazard".to_string(),
            vec!["/tiles/hazard/{z}/{x}/{y}.png".to_string()],
        )]),
        minzoom: 0,
        maxzoom: shyway_render::MAX_ZOOM,
        bounds: [b.min_lon, b.min_lat, b.max_lon, b.max_lat],
        center: [lon, lat, 14.0],
        attribution: ATTRIBUTION.into(),
    }))
}

/// `GET /tiles/{z}/{x}/{y}.png?profile=type1`
#[utoipa::path(get, path = "/tiles/{z}/{x}/{y}", tag = "maps",
    summary = "Street tile of a profile's graph (256 px PNG)",
    params(TilePath, ProfileQuery),
    responses(
        (status = 200, description = "The tile", content_type = "image/png", body = Binary),
        (status = 304, description = "Unchanged (If-None-Match)"),
        (status = 400, description = "Malformed address or unknown profile", body = ErrorBody),
        (status = 404, description = "No such tile at this zoom", body = ErrorBody),
        (status = 503, description = "Overloaded, timed out or shutting down; see Retry-After", body = ErrorBody),
    ))]
pub async fn base_tile(
    State(rs): State<RenderState>,
    Path(zxy): Path<(String, String, String)>,
    RawQuery(q): RawQuery,
    headers: HeaderMap,
) -> Result<Response> {
    tile(rs, Layer::Base, zxy, q, headers).await
}

/// `GET /tiles/hazard/{z}/{x}/{y}.png`
#[utoipa::path(get, path = "/tiles/hazard/{z}/{x}/{y}", tag = "maps",
    summary = "Hazard overlay tile (zone bands, intersections), transparent PNG",
    params(TilePath, ProfileQuery),
    responses(
        (status = 200, description = "The tile", content_type = "image/png", body = Binary),
        (status = 304, description = "Unchanged (If-None-Match)"),
        (status = 400, description = "Malformed address or unknown profile", body = ErrorBody),
        (status = 404, description = "No such tile at this zoom", body = ErrorBody),
        (status = 503, description = "Overloaded, timed out or shutting down; see Retry-After", body = ErrorBody),
    ))]
pub async fn hazard_tile(
    State(rs): State<RenderState>,
    Path(zxy): Path<(String, String, String)>,
    RawQuery(q): RawQuery,
    headers: HeaderMap,
) -> Result<Response> {
    tile(rs, Layer::Hazard, zxy, q, headers).await
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tile_addresses() {
        assert!(parse_tile("14", "8610", "5863.png").is_ok());
        for (z, x, y) in [
            ("21", "0", "0.png"),
            ("a", "0", "0.png"),
            ("3", "-1", "0.png"),
            ("3", "0", "0"),
            ("3", "0", "x.png"),
            ("99999999999", "0", "0.png"),
        ] {
            let e = parse_tile(z, x, y).unwrap_err();
            assert!(matches!(e, AppError::InvalidValue(_)), "{z}/{x}/{y}: {e:?}");
        }
        for (z, x, y) in [("3", "8", "0.png"), ("3", "0", "8.png")] {
            let e = parse_tile(z, x, y).unwrap_err();
            assert!(matches!(e, AppError::NotFound(_)), "{z}/{x}/{y}: {e:?}");
        }
    }
}
