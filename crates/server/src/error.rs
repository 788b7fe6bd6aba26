//! One error type for every endpoint, one JSON shape: `{"code": "...", "message": "..."}`.

use axum::Json;
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use utoipa::ToSchema;
use utoipa::openapi::schema::{ObjectBuilder, Type};

/// Every `code` an error body may carry.
pub const CODES: &[&str] = &[
    "InvalidQuery",
    "InvalidValue",
    "TooBig",
    "NoSegment",
    "NoRoute",
    "PayloadTooLarge",
    "UnsupportedMediaType",
    "NotFound",
    "MethodNotAllowed",
    "Overloaded",
    "Timeout",
    "ShuttingDown",
    "Internal",
];

fn error_codes() -> ObjectBuilder {
    ObjectBuilder::new()
        .schema_type(Type::String)
        .enum_values(Some(CODES.iter().copied()))
}

/// An error a client sees. Each variant has a stable `code`.
#[derive(Debug, thiserror::Error)]
pub enum AppError {
    /// A malformed or missing parameter.
    #[error("{0}")]
    InvalidQuery(String),
    /// A well-formed parameter with a value out of range.
    #[error("{0}")]
    InvalidValue(String),
    /// A box or request asks for more work than allowed.
    #[error("{0}")]
    TooBig(String),
    /// A point is too far from the street network.
    #[error("{0}")]
    NoSegment(String),
    /// No route exists between the points.
    #[error("{0}")]
    NoRoute(String),
    /// The request body is over the limit.
    #[error("{0}")]
    PayloadTooLarge(String),
    /// The request body is not JSON.
    #[error("{0}")]
    UnsupportedMediaType(String),
    /// No such resource.
    #[error("{0}")]
    NotFound(String),
    /// The path exists but does not take this method (the response keeps `Allow`).
    #[error("{0}")]
    MethodNotAllowed(String),
    /// Too many requests at once.
    #[error("the service is busy, try again shortly")]
    Overloaded,
    /// The request took longer than allowed.
    #[error("{0}")]
    Timeout(String),
    /// The service is shutting down and cancelled the request's work.
    #[error("the service is shutting down; try another replica or again shortly")]
    ShuttingDown,
    /// A bug or an I/O failure: logged, never shown in detail.
    #[error("internal error")]
    Internal(String),
}

/// A `Result` whose error is [`AppError`].
pub type Result<T> = std::result::Result<T, AppError>;

/// The JSON body of every error. The codes and their statuses: `InvalidQuery` (400, a
/// malformed or missing parameter, or a body that is not valid JSON), `InvalidValue` (400, a
/// well-formed value out of range: unknown preset or profile, NaN, ...), `TooBig` (400, more
/// work than the configured limits allow, refused before any work), `NoSegment` (422, a
/// point too far from the street network), `NoRoute` (422, no route between the points or
/// no network in the box), `PayloadTooLarge` (413), `UnsupportedMediaType` (415, the body is
/// not `application/json`), `NotFound` (404), `MethodNotAllowed` (405), `Overloaded`,
/// `Timeout` and `ShuttingDown` (503 with `Retry-After`), `Internal` (500, a bug).
#[derive(Debug, Serialize, ToSchema)]
pub struct ErrorBody {
    /// Stable machine-readable code.
    #[schema(schema_with = error_codes)]
    pub code: &'static str,
    /// Human-readable explanation.
    pub message: String,
}

impl AppError {
    /// The stable code and HTTP status of this error.
    pub fn code_and_status(&self) -> (&'static str, StatusCode) {
        match self {
            AppError::InvalidQuery(_) => ("InvalidQuery", StatusCode::BAD_REQUEST),
            AppError::InvalidValue(_) => ("InvalidValue", StatusCode::BAD_REQUEST),
            AppError::TooBig(_) => ("TooBig", StatusCode::BAD_REQUEST),
            AppError::NoSegment(_) => ("NoSegment", StatusCode::UNPROCESSABLE_ENTITY),
            AppError::NoRoute(_) => ("NoRoute", StatusCode::UNPROCESSABLE_ENTITY),
            AppError::PayloadTooLarge(_) => ("PayloadTooLarge", StatusCode::PAYLOAD_TOO_LARGE),
            AppError::UnsupportedMediaType(_) => {
                ("UnsupportedMediaType", StatusCode::UNSUPPORTED_MEDIA_TYPE)
            }
            AppError::NotFound(_) => ("NotFound", StatusCode::NOT_FOUND),
            AppError::MethodNotAllowed(_) => ("MethodNotAllowed", StatusCode::METHOD_NOT_ALLOWED),
            AppError::Overloaded => ("Overloaded", StatusCode::SERVICE_UNAVAILABLE),
            AppError::Timeout(_) => ("Timeout", StatusCode::SERVICE_UNAVAILABLE),
            AppError::ShuttingDown => ("ShuttingDown", StatusCode::SERVICE_UNAVAILABLE),
            AppError::Internal(_) => ("Internal", StatusCode::INTERNAL_SERVER_ERROR),
        }
    }
}

impl IntoResponse for AppError {
    fn into_response(self) -> Response {
        let (code, status) = self.code_and_status();
        let message = match &self {
            AppError::Internal(detail) => {
                tracing::error!(detail, "internal error");
                "internal error".to_string()
            }
            other => other.to_string(),
        };
        let mut response = (status, Json(ErrorBody { code, message })).into_response();
        if matches!(
            self,
            AppError::Overloaded | AppError::Timeout(_) | AppError::ShuttingDown
        ) {
            response
                .headers_mut()
                .insert(header::RETRY_AFTER, HeaderValue::from_static("1"));
        }
        response
    }
}

impl From<shyway_core::RouteError> for AppError {
    fn from(e: shyway_core::RouteError) -> Self {
        use shyway_core::RouteError as E;
        match e {
            E::TooFar { .. } => AppError::NoSegment(e.to_string()),
            E::NoRoute { .. } | E::OutOfRange { .. } => AppError::NoRoute(e.to_string()),
            E::SamePoint(_) | E::Invalid(_) => AppError::InvalidValue(e.to_string()),
            E::TooBig(m) => AppError::TooBig(m),
            // Only a request that is gone or a service going down sees its work cancelled.
            E::Cancelled => AppError::ShuttingDown,
        }
    }
}

impl From<shyway_core::BcError> for AppError {
    fn from(e: shyway_core::BcError) -> Self {
        AppError::from(shyway_core::RouteError::from(e))
    }
}

impl From<shyway_core::Cancelled> for AppError {
    fn from(_: shyway_core::Cancelled) -> Self {
        AppError::ShuttingDown
    }
}
