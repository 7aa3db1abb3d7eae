"""An interactive explorer, in the spirit of BRDF Explorer: ``brdfkit explore SOURCE ...``.

A local web page with a slider for the incidence angle θi and for every
parameter of each model source, and four views that follow them live: the
3-D lobe, a polar slice in the plane of incidence, the lit sphere (local
mode) and the directional albedo curve. Several SOURCEs overlay: lobes in
different colours, slices and albedo curves as several lines, spheres side by
side.

Framework: trame (Kitware), the web backend pyvista itself uses, with
trame-vtk's remote view and trame-vuetify's Vuetify 3 widgets. It was chosen
over Panel because

- the lobe is already a pyvista mesh (:func:`brdfkit.plots.lobes.lobe_mesh`):
  trame-vtk streams the very VTK render window brdfkit draws it in, rendered
  on the server offscreen through EGL as every other brdfkit lobe is, so the
  browser needs no WebGL (headless Chromium, remote desktops) and the page
  shows what ``brdfkit lobe`` writes; Panel's VTK pane re-implements the
  scene in vtk.js on the client (WebGL) and adds Bokeh;
- it is maintained by Kitware alongside VTK and pyvista, on a plain aiohttp
  server, with reactive state (a slider is a state variable; a change calls
  a Python function), which is all the page needs.

Modules: controls.py (sliders and dropdowns from the ParameterSpec list),
views.py (the four pictures, from brdfkit.plots and brdfkit.render), app.py
(the page, the server, :func:`serve` and :func:`explore_main`).
"""

from brdfkit.explore.app import explore_main, load_sources, serve

__all__ = ["explore_main", "load_sources", "serve"]
