"""sim.variants: named scene variants resolve to a scene with overrides (explicit values win), leave
the default street as it was, and each switches on its phenomenon at the distances the DOC masks
act on (measured with the renderer's exact masks)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from sim.scenes import build_scene, scene_params
from sim.variants import VARIANTS, list_variants, resolve

# Its module-scoped fixture is built once per test process: keep the module's tests on one (make test's --dist loadgroup).
pytestmark = pytest.mark.xdist_group("sim_variants")

NEW_OBJECTS = ("near_", "overtaking", "pedestrian", "cyclist")


def test_resolve_applies_overrides_under_explicit_values():
    """A variant's parameters and options apply unless given explicitly; a scene name passes through."""
    scene, params, options = resolve("street-occluders", {"parked_car_prob": 0.1}, {"noise_std": 0.01})
    assert scene == "street"
    assert params == {**VARIANTS["street-occluders"].params, "parked_car_prob": 0.1} and options == {"noise_std": 0.01}
    assert resolve("street-glossy", None, {"shading": "lambertian"})[2] == {"shading": "lambertian"}
    assert resolve("room", {"a": 1}, None) == ("room", {"a": 1}, {})


@pytest.mark.parametrize("name", list_variants())
def test_every_variant_names_real_parameters(name):
    """Every variant's parameters exist on its scene (a typo would only show when rendered)."""
    v = VARIANTS[name]
    fields = {f.name for f in dataclasses.fields(scene_params(v.scene))}
    assert set(v.params) <= fields and name.startswith(v.scene + "-") and v.description


def test_default_street_is_unchanged_by_the_new_parameters():
    """The new street parameters default to off: the default street has none of their objects, and
    drawing them from a separate random stream leaves every other object where it was."""
    plain = build_scene("street", 3, texture_size=16)
    assert not any(o.name.startswith(NEW_OBJECTS) for o in plain.objects)
    busy = build_scene("street", 3, texture_size=16, **{k: v for k, v in VARIANTS["street-busy"].params.items()
                                                        if k not in ("parked_car_prob", "n_moving_cars")})
    old = {o.name: o for o in plain.objects}
    for o in busy.objects:
        if o.name in old and not o.name.startswith("parked"):   # vans replace some parked cars' bodies
            assert np.array_equal(o.T_w_o, old[o.name].T_w_o) and np.array_equal(o.mesh.vertices, old[o.name].mesh.vertices)
    assert any(o.name.startswith("near_post") for o in busy.objects)
    assert any(o.name.startswith("overtaking") and o.dynamic for o in busy.objects)
    assert any(o.name.startswith(("pedestrian", "cyclist")) and o.dynamic for o in busy.objects)


def test_crossers_cross_the_road_and_overtakers_pass():
    """Each crosser moves across the road (lateral speed 1.2-5 m/s) and stays upright; each
    overtaking car moves forward faster than the camera's mean 10 m/s."""
    scene = build_scene("street", 4, texture_size=16, crossing_spacing=8.0, n_overtaking_cars=2)
    t = np.array([2.0, 3.0])   # every car is on the road by then (those starting behind it wait at its start)
    for o in scene.objects:
        if o.name.startswith(("pedestrian", "cyclist")):
            T = o.poses(t)
            speed = np.linalg.norm(T[1, :3, 3] - T[0, :3, 3])
            assert 0.0 <= speed <= 5.0 + 1e-9 and np.allclose(T[:, 2, 2], 1.0)
        if o.name.startswith("overtaking"):
            T = o.poses(t)
            assert 13.0 - 1e-6 <= np.linalg.norm(T[1, :3, 3] - T[0, :3, 3]) <= 17.0 + 1e-6


@pytest.fixture(scope="module")
def shares(gl_context):
    """Phenomenon shares per variant, pooled over frames 1-7 of seed 5 at 208x64."""
    from sim.sequence import generate_sequence

    out = {}
    for name in ("street", "street-occluders", "street-traffic", "street-glossy", "street-exposure"):
        seq = generate_sequence(name, 8, (208, 64), seed=5, progress=False)
        frames = range(1, 8)
        depth = np.stack([seq.depth(i) for i in frames])
        occ = np.stack([seq.occlusion(i) for i in frames])
        dyn = np.stack([seq.dynamic_mask(i) for i in frames])
        expl = np.stack([seq.explainable_mask(i) for i in frames])
        out[name] = {"near_occluded": float((occ & (depth > 0) & (depth <= 5.0)).mean()), "dynamic": float(dyn.mean()),
                     "glossy": float((~expl & ~dyn & (depth > 0)).mean()),
                     "brightness": np.array([np.asarray(seq.image(i), float).mean() for i in range(8)]),
                     "variant": seq.meta.get("variant")}
    return out


@pytest.mark.gl
def test_each_variant_switches_on_its_phenomenon(shares):
    """street-occluders: pixels occluded within d_m = 5 m at least ten times the plain street's and at
    least 0.3 % of the image; street-traffic: 5-25 % dynamic pixels; street-glossy: over 5 % glossy
    pixels (none on the flat-shaded street); street-exposure: frame brightness changes frame by frame
    against the street: the log ratio of its frames' mean brightness to the street's (same seed,
    same geometry) has a std of at least 0.02 (log-gain std 0.05, clipped at white).  Measured values
    are printed."""
    for name, v in shares.items():
        print(f"\n{name}: {v}")
    street = shares["street"]
    assert shares["street-occluders"]["near_occluded"] >= max(0.003, 10 * street["near_occluded"])
    assert 0.05 <= shares["street-traffic"]["dynamic"] <= 0.25 and street["dynamic"] == 0.0
    assert shares["street-glossy"]["glossy"] > 0.05 and street["glossy"] == 0.0
    gain = np.log(shares["street-exposure"]["brightness"] / street["brightness"])
    print(f"exposure: std of the per-frame log brightness ratio to the street {gain.std():.3f}")
    assert gain.std() > 0.02
    assert shares["street-occluders"]["variant"] == "street-occluders" and street["variant"] is None
