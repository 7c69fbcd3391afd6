"""A Mitsuba 3 BSDF plugin ``"bbm"``: any bbm BSDF string in a Mitsuba scene.

``import bbm.mitsuba`` registers the plugin for the current Mitsuba variant and for every
variant set afterwards::

    import mitsuba as mi
    mi.set_variant("llvm_ad_rgb")          # or "scalar_rgb"
    import bbm.mitsuba
    bsdf = mi.load_dict({"type": "bbm", "bsdf": "GGX(roughness = 0.2)"})

Properties: ``bsdf`` (the description: string, ``@FILE``, ``NAME:MATERIAL``) and optionally
``importer`` ("string" or "json").

Conventions. Mitsuba's ``si.wi`` points to where the path came from (the camera for radiance)
and ``wo`` to the next vertex (the light); Mitsuba's ``eval`` includes the cosine of ``wo``.
bbm's eval(wi, wo) is transport from -wi to wo with wi toward the light, so the plugin returns
``bbm.eval(wi = wo_mitsuba, wo = si.wi, unit = mode) · |cos θ(wo_mitsuba)|``, samples with
``bbm.sample(wo = si.wi, u = sample2)``, and returns Mitsuba's sample weight
f · |cos θ| / pdf. The lobes are Mitsuba components 0 (diffuse) and 1 (glossy). Like
Mitsuba's own reflection BSDFs (``FrontSide``), values and densities are zero unless both
directions are above the surface, and a draw below the horizon is a failed sample (weight 0):
bbm's pdf may keep the mass a sampler puts below the horizon, which Mitsuba's χ² test would
count against the histogram of the valid draws.

Differentiable parameters. For a model with exact derivatives (``Bsdf.eval_grad``), the
plugin exposes its parameter vector through ``traverse`` (keys like ``GGX.roughness`` or
``Lambertian.albedo[r]``, flagged differentiable), so ``mi.traverse(scene)`` and
``mi.ad.Adam`` optimise them; ``parameters_changed`` rebuilds the model (numbers clamped into
their bounds). In AD variants, ``eval`` and ``eval_pdf`` carry bbm's exact derivatives into
Dr.Jit's graph: the value is bbm's, plus Σ_j (θ_j − detach(θ_j)) · ∂f/∂θ_j, which is zero in
value and has the derivative ∂f/∂θ_j for each parameter θ_j (forward and reverse mode).
Derivatives with respect to the directions are not propagated (a moving surface's normal).

JIT variants (``llvm_*``, ``cuda_*``): the plugin evaluates on numpy arrays, so Dr.Jit must run
loops and virtual calls in evaluated mode; registering the plugin on such a variant turns
``dr.JitFlag.SymbolicLoops`` and ``dr.JitFlag.SymbolicCalls`` off (needed for any
Python-evaluated plugin). ``llvm_*`` needs libLLVM 15 or newer: set ``DRJIT_LIBLLVM_PATH`` to
e.g. Debian's ``/usr/lib/x86_64-linux-gnu/libLLVM-19.so`` (package ``libllvm19``).
"""

from __future__ import annotations

import numpy as np

import bbm

try:
    import drjit as dr
    import mitsuba as mi
except ImportError as e:  # pragma: no cover - depends on the environment
    raise ImportError("bbm.mitsuba needs Mitsuba 3: pip install mitsuba") from e

PLUGIN = "bbm"


def _n3(v) -> np.ndarray:
    """A Mitsuba 3-vector (scalar or JIT array) as an (N, 3) float64 array."""
    return np.array(v, dtype=np.float64).reshape(3, -1).T.copy()


def _n1(v) -> np.ndarray:
    return np.array(v, dtype=np.float64).reshape(-1)


def _front(wi: np.ndarray, wo: np.ndarray) -> np.ndarray:
    """Both directions above the surface: Mitsuba's one-sided reflection rule."""
    return (wi[:, 2] > 0) & (wo[:, 2] > 0)


def _jit() -> bool:
    return mi.variant() is not None and not mi.variant().startswith("scalar")


def _color(a: np.ndarray):
    """(N, 3) → mi.Color3f (a scalar color in scalar variants)."""
    if _jit():
        return mi.Color3f(np.ascontiguousarray(a.T, dtype=np.float32))
    return mi.Color3f(*(float(x) for x in a[0]))


def _float(a: np.ndarray):
    if _jit():
        return mi.Float(np.ascontiguousarray(a, dtype=np.float32))
    return mi.Float(float(a[0]))


def _vector(a: np.ndarray):
    if _jit():
        return mi.Vector3f(np.ascontiguousarray(a.T, dtype=np.float32))
    return mi.Vector3f(*(float(x) for x in a[0]))


_classes: dict = {}


def plugin_class():
    """The plugin's class for the current variant (``mi.BSDF`` differs per variant)."""
    variant = mi.variant()
    if variant not in _classes:
        _classes[variant] = _define()
    return _classes[variant]


def _define():
    class BbmBSDF(mi.BSDF):
        """Mitsuba BSDF backed by a bbm model (see the module's documentation)."""

        def __init__(self, props):
            mi.BSDF.__init__(self, props)
            text = props["bsdf"] if "bsdf" in props else None
            if text is None:
                raise ValueError('the "bbm" plugin needs a "bsdf" property, e.g. "GGX(roughness = 0.2)"')
            importer = props["importer"] if "importer" in props else None
            self.model = bbm.parse(str(text), importer=importer)
            self._init_parameters()
            diffuse = mi.BSDFFlags.DiffuseReflection | mi.BSDFFlags.FrontSide
            glossy = mi.BSDFFlags.GlossyReflection | mi.BSDFFlags.FrontSide
            self.m_components = [diffuse, glossy]
            self.m_flags = diffuse | glossy

        # -- differentiable parameters -----------------------------------------------------------
        def _init_parameters(self):
            """The parameter vector as Mitsuba floats, for a model with derivatives."""
            self._base, self._params = self.model, {}
            try:
                names, values = self.model.parameter_vector()
                one = np.array([[0.0, 0.0, 1.0]])
                self.model.eval_grad(one, one)
            except (TypeError, ValueError):
                return  # no derivatives: nothing for traverse to expose
            self._lower, self._upper = self.model.parameter_bounds()
            self._params = {n: mi.Float(float(v)) for n, v in zip(names, values)}

        def traverse(self, cb):
            flag = mi.ParamFlags.Differentiable
            put = cb.put if hasattr(cb, "put") else cb.put_parameter  # Mitsuba < 3.6
            for name, value in self._params.items():
                put(name, value, flag)

        def parameters_changed(self, keys=()):
            if not self._params:
                return
            x = np.array([float(dr.detach(v)[0]) for v in self._params.values()])
            x = np.clip(x, self._lower, self._upper)
            self.model = self._base.with_parameter_vector(x)

        def _tracked(self):
            """The parameters whose gradients Dr.Jit tracks now (AD variants only)."""
            if not self._params or not dr.is_diff_v(mi.Float):
                return []
            return [(j, v) for j, v in enumerate(self._params.values()) if dr.grad_enabled(v)]

        # -- the query of a Mitsuba call in bbm's terms -------------------------------------------
        @staticmethod
        def _component(ctx) -> str | None:
            d = bool(ctx.is_enabled(mi.BSDFFlags.DiffuseReflection, 0))
            g = bool(ctx.is_enabled(mi.BSDFFlags.GlossyReflection, 1))
            return {(True, True): "all", (True, False): "diffuse", (False, True): "specular"}.get((d, g))

        @staticmethod
        def _unit(ctx) -> str:
            return "importance" if ctx.mode == mi.TransportMode.Importance else "radiance"

        def _eval(self, ctx, si, wo, tracked=()):
            """(f · |cos θ_wo| (N, 3), pdf (N,), d(f · |cos|)/dθ_j (N, P, 3) or None) as numpy
            arrays; the derivatives only when parameters are `tracked`."""
            c = self._component(ctx)
            wi_b, wo_b = _n3(wo), _n3(si.wi)
            if c is None:
                return np.zeros((len(wi_b), 3)), np.zeros(len(wi_b)), None
            unit = self._unit(ctx)
            cos = np.abs(wi_b[:, 2:3])
            p = self.model.pdf(wi_b, wo_b, component=c, unit=unit)
            if not tracked:
                return self.model.eval(wi_b, wo_b, component=c, unit=unit) * cos, p, None
            f, df, _ = self.model.eval_grad(wi_b, wo_b, component=c, unit=unit)
            return f * cos, p, df[:, :len(self._params)] * cos[:, None, :]

        def _value(self, f, df, tracked):
            """bbm's value with its parameter derivatives attached for Dr.Jit's AD."""
            value = _color(f)
            for j, theta in tracked:
                value += (theta - dr.detach(theta)) * _color(df[:, j])
            return value

        def eval(self, ctx, si, wo, active=True):
            tracked = self._tracked()
            f, _, df = self._eval(ctx, si, wo, tracked)
            return dr.select(active, self._value(f, df, tracked), 0.0)

        def pdf(self, ctx, si, wo, active=True):
            _, p, _ = self._eval(ctx, si, wo)
            return dr.select(active, _float(p), 0.0)

        def eval_pdf(self, ctx, si, wo, active=True):
            tracked = self._tracked()
            f, p, df = self._eval(ctx, si, wo, tracked)
            return (dr.select(active, self._value(f, df, tracked), 0.0),
                    dr.select(active, _float(p), 0.0))

        def sample(self, ctx, si, sample1, sample2, active=True):
            c = self._component(ctx)
            wo_b = _n3(si.wi)
            n = len(wo_b)
            if c is None:
                wi, pdf, lobe = np.zeros((n, 3)), np.zeros(n), np.zeros(n, dtype=np.uint8)
            else:
                u = np.clip(np.stack([_n1(sample2.x), _n1(sample2.y)], axis=1), 0.0, 1.0)
                wi, pdf, lobe = self.model.sample(wo_b, u, component=c, unit=self._unit(ctx))
                wi, pdf, lobe = np.atleast_2d(wi), np.atleast_1d(pdf), np.atleast_1d(lobe)
            ok = pdf > 0
            f = self.model.eval(wi, wo_b, component=c or "all", unit=self._unit(ctx))
            weight = np.where(ok[:, None], f * np.abs(wi[:, 2:3]) / np.where(ok, pdf, 1.0)[:, None], 0.0)
            bs = mi.BSDFSample3f()
            bs.wo = _vector(wi)
            bs.pdf = _float(np.where(ok, pdf, 0.0))
            bs.eta = 1.0
            diffuse = lobe == bbm.DIFFUSE
            flag_d, flag_g = int(mi.BSDFFlags.DiffuseReflection), int(mi.BSDFFlags.GlossyReflection)
            types = np.where(diffuse, flag_d, flag_g).astype(np.uint32)
            comps = np.where(diffuse, 0, 1).astype(np.uint32)
            if _jit():
                bs.sampled_type = mi.UInt32(types)
                bs.sampled_component = mi.UInt32(comps)
            else:
                bs.sampled_type = int(types[0])
                bs.sampled_component = int(comps[0])
            return bs, dr.select(active, _color(weight), 0.0)

        def to_string(self):
            return f"BbmBSDF[bsdf = {self.model}]"

    return BbmBSDF


def register() -> None:
    """Register the ``"bbm"`` plugin for the current Mitsuba variant (done on import and on
    every ``mi.set_variant``)."""
    if mi.variant() is None:
        return
    if _jit():
        dr.set_flag(dr.JitFlag.SymbolicLoops, False)
        dr.set_flag(dr.JitFlag.SymbolicCalls, False)
    cls = plugin_class()
    mi.register_bsdf(PLUGIN, lambda props: cls(props))


def _on_variant(old, new):
    register()


register()
mi.detail.add_variant_callback(_on_variant)
