"""Global illumination through Mitsuba 3, with any brdfkit SOURCE as a Mitsuba BSDF.

:mod:`~brdfkit.render.mitsuba.variant` picks the variant, :mod:`~brdfkit.render.mitsuba.bsdf`
is the ``brdfkit`` BSDF plugin.
"""
