//! `GET /openapi.json`: the OpenAPI 3.1 document of every endpoint, assembled by `utoipa`
//! from the handlers' own `#[utoipa::path]` declarations and the types they read and write
//! (`IntoParams` query types, `ToSchema` bodies). The static files of the page are served by
//! tower-http, not by a handler: their paths are added here. `tests/openapi.rs` checks the
//! document against the router, and `tests/fuzz/schemathesis.sh` runs it against the live
//! service.

use crate::routes::{figures, flows, hazard_layer, health, route, simulate, tiles};
use crate::state::AppState;
use axum::Json;
use axum::extract::State;
use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Response};
use serde_json::Value;
use std::sync::OnceLock;
use utoipa::OpenApi;
use utoipa::openapi::path::{HttpMethod, OperationBuilder, ParameterBuilder, ParameterIn};
use utoipa::openapi::{ContentBuilder, PathItem, Required, ResponseBuilder, ResponsesBuilder};

/// The document, built once.
pub fn document() -> &'static utoipa::openapi::OpenApi {
    static DOC: OnceLock<utoipa::openapi::OpenApi> = OnceLock::new();
    DOC.get_or_init(|| {
        let mut doc = ApiDoc::openapi();
        doc.info.version = env!("CARGO_PKG_VERSION").to_string();
        for (path, item) in static_paths() {
            doc.paths.paths.insert(path.into(), item);
        }
        // utoipa drops `required` from a parameter whose schema is given by `schema_with`.
        for (path, item) in doc.paths.paths.iter_mut() {
            let required: &[&str] = match path.as_str() {
                "/route" | "/route.png" => &["from", "to"],
                "/hazard-layer" | "/hazard-layer.png" => &["bbox"],
                "/simulate" | "/simulate.png" => &["preset"],
                _ => &[],
            };
            for op in [&mut item.get, &mut item.post].into_iter().flatten() {
                for p in op.parameters.iter_mut().flatten() {
                    if required.contains(&p.name.as_str()) {
                        p.required = Required::True;
                    }
                    // `/simulate.png` shares `/simulate`'s query but draws PNG only.
                    if path == "/simulate.png" && p.name == "format" {
                        p.schema = Some(crate::routes::params::string_enum(&["png"]).into());
                    }
                }
            }
        }
        doc
    })
}

/// The document for a running service: the `profile` parameters list the configured
/// profiles, and the examples (points, boxes, tiles) lie in the loaded city, so that every
/// example request is one the service can answer.
pub fn document_for(state: &AppState) -> Value {
    let mut doc = serde_json::to_value(document()).expect("the document serialises");
    let city = state.city();
    let profiles: Vec<Value> = city.graphs.keys().cloned().map(Value::String).collect();
    let centre = city
        .graphs
        .get("type1")
        .or_else(|| city.graphs.values().next())
        .map(|g| {
            let median = |mut v: Vec<f64>| {
                v.sort_by(f64::total_cmp);
                v.get(v.len() / 2).copied().unwrap_or(0.0)
            };
            (
                median(g.nodes().map(|(_, n)| n.pos.lat).collect()),
                median(g.nodes().map(|(_, n)| n.pos.lon).collect()),
            )
        });
    let mut examples: Vec<(&str, Value)> = Vec::new();
    if let Some((lat, lon)) = centre {
        // About 400 m apart, and a box of about 800 m around the centre.
        let d = 0.0036;
        examples.push(("from", Value::String(format!("{lat:.5},{lon:.5}"))));
        examples.push((
            "to",
            Value::String(format!("{:.5},{:.5}", lat + d * 0.7, lon + d * 0.7)),
        ));
        examples.push(("anchor", Value::String(format!("{lat:.5},{lon:.5}"))));
        examples.push((
            "bbox",
            Value::String(format!(
                "{:.5},{:.5},{:.5},{:.5}",
                lon - d,
                lat - d,
                lon + d,
                lat + d
            )),
        ));
        let z = 15;
        let n = f64::from(1u32 << z);
        let x = ((lon + 180.0) / 360.0 * n).floor();
        let y = ((1.0 - lat.to_radians().tan().asinh() / std::f64::consts::PI) / 2.0 * n).floor();
        examples.push(("z", Value::from(z)));
        examples.push(("x", Value::from(x as u64)));
        examples.push(("y", Value::String(format!("{}.png", y as u64))));
    }
    let limits = &state.config().limits;
    let crowd = crate::routes::simulate::crowd_cap(&crate::routes::simulate::limits_of(limits));
    let maxima: [(&str, Value); 3] = [
        ("box_m", Value::from(limits.max_box_side_m)),
        ("pedestrians", Value::from(crowd)),
        ("pmds", Value::from(crowd)),
    ];
    let schemas = &mut doc["components"]["schemas"];
    // The body of `POST /route` is one object: the route and hazard parameters, zones and
    // usage, and nothing else (serde's `flatten` becomes an `allOf` that allows any key).
    if let Some(parts) = schemas["RouteBody"]["allOf"].as_array().cloned() {
        let mut props = serde_json::Map::new();
        let mut required = Vec::new();
        for part in parts {
            let part = match part["$ref"].as_str() {
                Some(r) => schemas[r.trim_start_matches("#/components/schemas/")].clone(),
                None => part,
            };
            props.extend(part["properties"].as_object().cloned().unwrap_or_default());
            required.extend(part["required"].as_array().cloned().unwrap_or_default());
        }
        props["profile"]["enum"] = Value::Array(profiles.clone());
        props["box_m"]["maximum"] = Value::from(limits.max_box_side_m);
        schemas["RouteBody"] = serde_json::json!({
            "type": "object",
            "description": schemas["RouteBody"]["description"],
            "properties": props,
            "required": required,
            "additionalProperties": false,
            // IC weighs usage counts only with `ic_max` above 0.
            "dependentSchemas": {"usage": {"required": ["ic_max"], "properties": {"ic_max": {"exclusiveMinimum": 0}}}},
        });
    }
    if let Some(paths) = doc.get_mut("paths").and_then(Value::as_object_mut) {
        for op in paths.values_mut().filter_map(Value::as_object_mut) {
            for operation in op.values_mut() {
                let Some(params) = operation
                    .get_mut("parameters")
                    .and_then(Value::as_array_mut)
                else {
                    continue;
                };
                for param in params {
                    let name = param["name"].as_str().unwrap_or_default().to_string();
                    if name == "profile" {
                        param["schema"]["enum"] = Value::Array(profiles.clone());
                        param["example"] = profiles.first().cloned().unwrap_or(Value::Null);
                    }
                    if let Some((_, max)) = maxima.iter().find(|(k, _)| *k == name) {
                        param["schema"]["maximum"] = max.clone();
                    }
                    if let Some((_, v)) = examples.iter().find(|(k, _)| *k == name) {
                        param["example"] = v.clone();
                    }
                }
            }
        }
    }
    doc
}

/// `GET /openapi.json`.
#[utoipa::path(get, path = "/openapi.json", tag = "service",
    summary = "This document",
    responses((status = 200, description = "OpenAPI 3.1", body = Object)))]
pub async fn openapi_json(State(state): State<AppState>) -> Response {
    let mut response = Json(document_for(&state)).into_response();
    response.headers_mut().insert(
        header::CACHE_CONTROL,
        HeaderValue::from_static("public, max-age=300"),
    );
    response
}

#[derive(OpenApi)]
#[openapi(
    info(
        title = "Shyway",
        description = "Socially acceptable routing for personal mobility devices (PMDs) and \
            social force simulation of PMDs and pedestrians in shared spaces, on OpenStreetMap \
            data. Every error has the shape `{\"code\": ..., \"message\": ...}` with a stable \
            `code`. Map data © OpenStreetMap contributors, ODbL 1.0.",
        license(name = "MIT OR Apache-2.0", identifier = "MIT OR Apache-2.0"),
    ),
    paths(
        health::health,
        crate::metrics::render,
        openapi_json,
        route::get_route,
        route::post_route,
        hazard_layer::get_hazard_layer,
        simulate::get_simulate,
        simulate::post_simulate,
        simulate::get_simulate_png,
        flows::post_flows,
        flows::get_flows,
        flows::delete_flows,
        crate::routes::place::post_simulate_place,
        crate::routes::zones::get_zones,
        tiles::tilejson,
        tiles::base_tile,
        tiles::hazard_tile,
        figures::hazard_layer_png,
        figures::route_png,
        tiles::favicon,
    ),
    tags(
        (name = "service", description = "Status, metrics and this document"),
        (name = "routing", description = "Routes and the hazard layer (the study's equation 2)"),
        (name = "flows", description = "Origin-destination batches: edge flows and what-if comparisons, as background jobs"),
        (name = "simulation", description = "Social force simulation of shared spaces"),
        (name = "maps", description = "Map tiles, figures and the browser map"),
    )
)]
struct ApiDoc;

/// The page and its files, served by tower-http's `ServeFile`/`ServeDir` (`tiles::router`).
fn static_paths() -> Vec<(&'static str, PathItem)> {
    let ok = |what: &str, content_type: &str| {
        ResponseBuilder::new().description(what).content(
            content_type,
            ContentBuilder::new()
                .schema(Some(if content_type == "text/html" {
                    utoipa::openapi::schema::ObjectBuilder::new()
                        .schema_type(utoipa::openapi::schema::Type::String)
                        .into()
                } else {
                    <crate::routes::png::Binary as utoipa::PartialSchema>::schema()
                }))
                .build(),
        )
    };
    let page = || {
        OperationBuilder::new()
            .tag("maps")
            .summary(Some("The browser map"))
            .responses(
                ResponsesBuilder::new()
                    .response("200", ok("HTML page", "text/html"))
                    .response("304", ResponseBuilder::new().description("Unchanged")),
            )
            .build()
    };
    let file = OperationBuilder::new()
        .tag("maps")
        .summary(Some("Files of the browser map (scripts, styles, Leaflet)"))
        .parameter(
            ParameterBuilder::new()
                .name("file")
                .parameter_in(ParameterIn::Path)
                .required(Required::True)
                .description(Some("Path under `static/`, e.g. `js/main.js`."))
                .schema(Some(
                    utoipa::openapi::schema::ObjectBuilder::new()
                        .schema_type(utoipa::openapi::schema::Type::String),
                )),
        )
        .responses(
            ResponsesBuilder::new()
                .response("200", ok("The file", "application/octet-stream"))
                .response("304", ResponseBuilder::new().description("Unchanged"))
                .response(
                    "404",
                    ResponseBuilder::new().description("No such file").content(
                        "application/json",
                        ContentBuilder::new()
                            .schema(Some(utoipa::openapi::Ref::from_schema_name("ErrorBody")))
                            .build(),
                    ),
                ),
        )
        .build();
    vec![
        ("/", PathItem::new(HttpMethod::Get, page())),
        ("/index.html", PathItem::new(HttpMethod::Get, page())),
        ("/static/{file}", PathItem::new(HttpMethod::Get, file)),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_document_is_openapi_3_1_and_serialises() {
        let json = serde_json::to_value(document()).unwrap();
        assert_eq!(json["openapi"], "3.1.0");
        assert!(json["paths"]["/route"]["get"]["parameters"].is_array());
        assert!(json["components"]["schemas"]["ErrorBody"].is_object());
    }
}
