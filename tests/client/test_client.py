"""Calls the running service through the client generated from its own GET /openapi.json.

Run by tests/client/run.sh, which generates the package `shyway_client` and puts it on the path:
    python tests/client/test_client.py http://127.0.0.1:PORT
Every call goes through the generated functions and models: a request the document does not
describe, or an answer that does not parse into the documented model, fails here.
"""

import sys

from shyway_client import Client
from shyway_client.api.routing import get_hazard_layer, get_route, post_route
from shyway_client.api.service import health
from shyway_client.api.simulation import get_simulate, post_simulate
from shyway_client.models import (
    EdgeFeature,
    ErrorBody,
    ErrorBodyCode,
    GetSimulatePreset,
    LayerCollection,
    NodeFeature,
    RouteBody,
    RouteCollection,
    RouteKind,
    ScenarioBody,
    SimCollection,
    TrajectoryProperties,
    ZoneFeature,
)


def main(base: str) -> None:
    client = Client(base_url=base, timeout=60.0, raise_on_unexpected_status=True)

    h = health.sync(client=client)
    assert h is not None and h.status == "ok", h
    centre = h.area.centre.additional_properties
    lat, lon = centre["lat"], centre["lon"]
    print(f"health: {h.city}, {len(h.graphs.additional_properties)} profiles, centre {lat:.4f},{lon:.4f}")

    # A route of about 400 m from the network's centre.
    start, end = f"{lat:.5f},{lon:.5f}", f"{lat + 0.0025:.5f},{lon + 0.0025:.5f}"
    r = get_route.sync(client=client, from_=start, to=end)
    assert isinstance(r, RouteCollection), r
    kinds = [f.properties.kind for f in r.features]
    assert kinds == [RouteKind.SOCIAL, RouteKind.SHORTEST], kinds
    social, shortest = (f.properties for f in r.features)
    assert social.length_m >= shortest.length_m > 0, (social.length_m, shortest.length_m)
    assert len(r.features[0].geometry.coordinates) >= 2 and social.node_ids
    assert r.meta.profile == "type1" and r.meta.subnetwork.edges > 0
    print(f"route: social {social.length_m} m (+{social.increment_pct} %), shortest {shortest.length_m} m")

    body = RouteBody.from_dict({"from": [lat, lon], "to": [lat + 0.0025, lon + 0.0025], "preset": "table1-col3"})
    r = post_route.sync(client=client, body=body)
    assert isinstance(r, RouteCollection), r
    assert r.meta.params.additional_properties["haz"], r.meta.params
    print(f"POST /route: {len(r.features)} features")

    d = 0.003
    bbox = f"{lon - d:.5f},{lat - d:.5f},{lon + d:.5f},{lat + d:.5f}"
    layer = get_hazard_layer.sync(client=client, bbox=bbox)
    assert isinstance(layer, LayerCollection), layer
    edges = [f for f in layer.features if isinstance(f, EdgeFeature)]
    zones = [f for f in layer.features if isinstance(f, ZoneFeature)]
    nodes = [f for f in layer.features if isinstance(f, NodeFeature)]
    assert edges and len(edges) == layer.meta.subnetwork.edges, (len(edges), layer.meta.subnetwork)
    assert all(e.properties.score >= 0 and e.properties.length_m > 0 for e in edges)
    print(f"hazard layer: {len(edges)} edges, {len(zones)} zones, {len(nodes)} classified nodes")

    s = get_simulate.sync(client=client, preset=GetSimulatePreset.TWO_OPPOSITE, seed=3)
    assert isinstance(s, SimCollection), s
    trajectories = [f.properties for f in s.features if isinstance(f.properties, TrajectoryProperties)]
    assert len(trajectories) == 2 and all(len(t.times) >= 2 for t in trajectories), trajectories
    print(f"simulate: {len(trajectories)} trajectories, dt {s.meta.dt_s} s")

    scenario = ScenarioBody.from_dict({
        "agents": [
            {"position": [0, 0], "velocity": [1, 0], "goal": [10, 0], "kind": "type1"},
            {"position": [10, 0.3], "velocity": [-1, 0], "goal": [0, 0.3]},
        ],
        "obstacles": [[5, 1, 5, 3]],
        "max_time_s": 30,
    })
    s = post_simulate.sync(client=client, body=scenario)
    assert isinstance(s, SimCollection), s
    arrived = s.meta.metrics.additional_properties["arrived"]
    assert arrived == 2, s.meta.metrics
    print(f"POST /simulate: {arrived} of 2 arrived")

    # Errors are documented answers too: decoded as ErrorBody, with their status.
    client = Client(base_url=base, timeout=60.0)
    e = get_route.sync_detailed(client=client, from_="0,0", to="0.001,0.001")
    assert e.status_code == 422 and isinstance(e.parsed, ErrorBody), e
    assert e.parsed.code == ErrorBodyCode.NOSEGMENT, e.parsed
    e = get_hazard_layer.sync_detailed(client=client, bbox=f"{lon + d},{lat},{lon - d},{lat + d}")
    assert e.status_code == 400 and isinstance(e.parsed, ErrorBody), e
    assert e.parsed.code == ErrorBodyCode.INVALIDVALUE, e.parsed
    print(f"errors: {ErrorBodyCode.NOSEGMENT.value} (422), {ErrorBodyCode.INVALIDVALUE.value} (400)")


if __name__ == "__main__":
    main(sys.argv[1])
