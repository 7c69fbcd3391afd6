"""Inverse rendering through the Mitsuba plugin: a sphere lit by point lights, the target
rendered with Mitsuba's own roughconductor (GGX, alpha 0.3); the scene's bbm GGX starts at
roughness 0.6 and Mitsuba's Adam, on the image loss, with the gradients coming from bbm's
exact derivatives through ``mi.traverse``, brings it back within 0.02 of 0.3."""

import numpy as np
import pytest

mi = pytest.importorskip("mitsuba", reason="Mitsuba 3 is not installed (pip install mitsuba)")
import drjit as dr  # noqa: E402

from conftest import mitsuba_llvm_or_skip  # noqa: E402

KEY = "sphere.bsdf.GGX.roughness"


def scene(bsdf):
    look = mi.ScalarTransform4f().look_at(origin=[0, 0, 4], target=[0, 0, 0], up=[0, 1, 0])
    light = lambda p, i: {"type": "point", "position": p,
                          "intensity": {"type": "rgb", "value": [i, i, i]}}
    return mi.load_dict({
        "type": "scene",
        "integrator": {"type": "direct"},
        "sensor": {"type": "perspective", "fov": 32, "to_world": look,
                   "film": {"type": "hdrfilm", "width": 40, "height": 40,
                            "rfilter": {"type": "box"}},
                   "sampler": {"type": "independent", "sample_count": 8}},
        "sphere": {"type": "sphere", "bsdf": bsdf},
        "key": light([2.0, 2.0, 3.0], 60.0),
        "fill": light([-2.5, 0.5, 2.0], 30.0),
    })


def test_traverse_exposes_the_models_parameters():
    mitsuba_llvm_or_skip()
    import bbm.mitsuba  # noqa: F401
    params = mi.traverse(scene({"type": "bbm", "bsdf": "GGX(roughness = 0.6)"}))
    assert KEY in params and "sphere.bsdf.GGX.eta" in params
    params[KEY] = 0.45
    params.update()
    s = str(params)
    assert "GGX.roughness" in s


def test_adam_recovers_the_roughness_of_mitsubas_roughconductor():
    mitsuba_llvm_or_skip()
    import bbm.mitsuba  # noqa: F401
    target = mi.render(scene({"type": "roughconductor", "distribution": "ggx", "alpha": 0.3,
                              "eta": 1.5, "k": 0.0}), spp=64, seed=1)
    s = scene({"type": "bbm", "bsdf": "GGX(roughness = 0.6, eta = 1.5, albedo = 1)"})
    params = mi.traverse(s)
    opt = mi.ad.Adam(lr=0.03)
    opt[KEY] = params[KEY]
    params.update(opt)
    history = []
    for it in range(60):
        opt.set_learning_rate(0.03 * 0.95 ** max(it - 15, 0))  # settle after the approach
        image = mi.render(s, params, spp=8, seed=100 + it)
        loss = dr.mean(dr.square(image - target), axis=None)
        dr.backward(loss)
        opt.step()
        opt[KEY] = dr.clip(opt[KEY], 0.02, 1.0)
        params.update(opt)
        history.append(float(params[KEY][0]))
    print("roughness history", [round(h, 4) for h in history])
    final = np.mean(history[-5:])
    assert abs(final - 0.3) < 0.02, history
