//! The one `router()` of the service, with its middleware.

use crate::error::AppError;
use crate::routes;
use crate::state::AppState;
use axum::Router;
use axum::error_handling::HandleErrorLayer;
use axum::routing::{get, post};
use std::time::Duration;
use tower::ServiceBuilder;
use tower_http::compression::CompressionLayer;
use tower_http::trace::{DefaultOnResponse, TraceLayer};

/// Builds the service: every route and layer, around `state`.
pub fn router(state: AppState) -> Router {
    crate::metrics::handle();
    let limits = &state.config().limits;
    let timeout = Duration::from_secs_f64(limits.request_timeout_s);
    // Overload sheds with 503 + Retry-After instead of queueing without bound.
    let bounded = ServiceBuilder::new()
        .layer(HandleErrorLayer::new(overload_or_timeout))
        .load_shed()
        .concurrency_limit(limits.max_concurrent_requests)
        .timeout(timeout);
    Router::new()
        .route(
            "/route",
            get(routes::route::get_route).post(routes::route::post_route),
        )
        .route("/hazard-layer", get(routes::hazard_layer::get_hazard_layer))
        .route(
            "/simulate",
            get(routes::simulate::get_simulate).post(routes::simulate::post_simulate),
        )
        .route("/simulate.png", get(routes::simulate::get_simulate_png))
        .route("/flows", post(routes::flows::post_flows))
        .route(
            "/flows/{id}",
            get(routes::flows::get_flows).delete(routes::flows::delete_flows),
        )
        .route("/simulate/place", post(routes::place::post_simulate_place))
        .route("/zones", get(routes::zones::get_zones))
        // Tiles, figures and the browser map (`/`, `/static/...`).
        .merge(routes::tiles::router(&state))
        .fallback(not_found)
        .layer(axum::extract::DefaultBodyLimit::max(limits.max_body_bytes))
        .layer(bounded)
        // A declared Content-Length over the limit is refused before the body is read.
        .layer(tower_http::limit::RequestBodyLimitLayer::new(
            limits.max_body_bytes,
        ))
        // Outside the concurrency limit: probes and scrapes still answer while the service
        // sheds load (a liveness probe must not restart a replica for being busy).
        .route("/health", get(routes::health::health))
        .route("/metrics", get(crate::metrics::render))
        .route("/openapi.json", get(crate::openapi::openapi_json))
        // Inside compression, so the tag is the body's, whatever the encoding.
        .layer(axum::middleware::from_fn(crate::middleware::etag))
        .layer(axum::middleware::from_fn(crate::middleware::json_errors))
        .layer(CompressionLayer::new())
        .layer(tower::util::option_layer(crate::middleware::cors(
            &state.config().cors_origins,
        )))
        .layer(axum::middleware::from_fn(crate::metrics::track))
        .layer(
            TraceLayer::new_for_http()
                .make_span_with(crate::metrics::request_span)
                .on_response(DefaultOnResponse::new().level(tracing::Level::INFO)),
        )
        .with_state(state)
}

async fn overload_or_timeout(err: tower::BoxError) -> AppError {
    if err.is::<tower::timeout::error::Elapsed>() {
        AppError::Timeout("the request took longer than the configured timeout".into())
    } else if err.is::<tower::load_shed::error::Overloaded>() {
        AppError::Overloaded
    } else {
        AppError::Internal(err.to_string())
    }
}

async fn not_found(uri: axum::http::Uri) -> AppError {
    AppError::NotFound(format!("no endpoint at {}", uri.path()))
}
