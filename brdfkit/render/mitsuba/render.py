"""Rendering a scene dictionary with Mitsuba 3: the variant, the loop flags, the image.

:func:`render_dict` sets the variant (:mod:`.variant`), builds the scene with every brdfkit
SOURCE as the ``brdfkit`` BSDF (:mod:`.bsdf`), turns Dr.Jit's symbolic loops and calls off
where an evaluated (numpy) BSDF is present and back on after, renders, and returns linear
RGB with every pixel finite: NaN and ±inf pixels (a path through a singular lobe, a
numerical failure) are set to 0 and counted; ``clamp`` L clips every channel to [0, L].
"""

from __future__ import annotations

import contextlib
import time

import numpy as np

from brdfkit.errors import BRDFKitError
from brdfkit.render.mitsuba import variant
from brdfkit.render.mitsuba.bsdf import bsdf, needs_evaluated_loops


def material_function(texts: dict | None = None):
    """``material(brdf)``: the brdfkit BSDF of a SOURCE object (``texts`` maps id(brdf) to
    the (text, params) it was named by)."""
    texts = texts or {}

    def material(brdf):
        text, params = texts.get(id(brdf), (None, None))
        return bsdf(brdf, text, params)

    return material


def brdfkit_bsdfs(tree) -> list:
    """The brdfkit BSDF objects anywhere in a scene dictionary."""
    if hasattr(tree, "source_text"):
        return [tree]
    if isinstance(tree, dict):
        return [b for v in tree.values() for b in brdfkit_bsdfs(v)]
    return []


@contextlib.contextmanager
def loop_flags(evaluated: bool):
    """Symbolic loops and calls off while ``evaluated`` (restored after)."""
    import drjit as dr

    flags = (dr.JitFlag.SymbolicLoops, dr.JitFlag.SymbolicCalls)
    before = [dr.flag(f) for f in flags]
    try:
        for f in flags:
            dr.set_flag(f, not evaluated)
        yield
    finally:
        for f, b in zip(flags, before, strict=True):
            dr.set_flag(f, b)


def render_dict(build, *, spectral: bool = False, spp: int | None = 16, seed: int = 0,
                clamp: float | None = None) -> tuple[np.ndarray, dict]:
    """(H × W × 3 linear sRGB, info) of the scene dictionary ``build()`` returns, called
    once the variant is set (module doc); ``spp`` None takes the scene's sampler's."""
    mi = variant.use(spectral)
    import drjit as dr

    scene = build()
    ours = brdfkit_bsdfs(scene)
    evaluated = needs_evaluated_loops(ours)
    start = time.perf_counter()
    with loop_flags(evaluated):
        try:
            loaded = mi.load_dict(scene)
        except RuntimeError as e:
            raise BRDFKitError(f"Mitsuba refused the scene: {str(e).splitlines()[0]}") from None
        spp = int(spp or loaded.sensors()[0].sampler().sample_count())
        image = mi.render(loaded, spp=spp, seed=int(seed))
        dr.eval(image)
        values = np.array(image, dtype=np.float64)[..., :3]
    seconds = time.perf_counter() - start
    bad = ~np.isfinite(values)
    values[bad] = 0.0
    values = np.maximum(values, 0.0)
    if clamp is not None:
        values = np.minimum(values, float(clamp))
    info = {"engine": f"Mitsuba {mi.__version__}", "variant": mi.variant(),
            "integrator": scene.get("integrator", {}).get("type"),
            "bsdfs": [b.to_string() for b in ours], "symbolic_loops": not evaluated,
            "spp": spp, "non_finite_pixels": int(bad.any(-1).sum()), "clamp": clamp,
            "seconds": seconds}
    return values, info


def render_spheres(scene, camera, *, mode: str = "global", bands="rgb", spp: int = 16,
                   seed: int = 0, max_bounces: int = 8, fog: str | None = None,
                   clamp: float | None = None, texts: dict | None = None):
    """A brdfkit sphere scene (:class:`brdfkit.render.scene.Scene`) rendered by Mitsuba
    (:func:`brdfkit.render.mitsuba.scenes.sphere_scene`): (values, info)."""
    from brdfkit.render.mitsuba import scenes
    from brdfkit.spectral.bands import Bands

    medium = scenes.fog(fog) if fog else None
    spectral = not Bands.parse(bands).is_rgb
    return render_dict(lambda: scenes.sphere_scene(
        scene, camera, material_function(texts), mode=mode, spp=spp,
        max_bounces=max_bounces, fog_medium=medium), spectral=spectral, spp=spp, seed=seed,
        clamp=clamp)


def render_cornell(brdf, *, size: int = 256, bands="rgb", spp: int = 64, seed: int = 0,
                   max_bounces: int = 8, fog: str | None = None, clamp: float | None = None,
                   texts: dict | None = None, glass: bool = True):
    """The Cornell box holding ``brdf`` (:func:`brdfkit.render.mitsuba.scenes.cornell_scene`):
    (values, info)."""
    from brdfkit.render.mitsuba import scenes
    from brdfkit.spectral.bands import Bands

    medium = scenes.fog(fog) if fog else None
    spectral = not Bands.parse(bands).is_rgb
    return render_dict(lambda: scenes.cornell_scene(
        brdf, material_function(texts), size=size, spp=spp, max_bounces=max_bounces,
        fog_medium=medium, glass=glass), spectral=spectral, spp=spp, seed=seed, clamp=clamp)
